"""Networks, the ROA actor and the multi-stream storage: shapes, sizes from the observations, latent switching."""

from __future__ import annotations

import pytest
import torch
from rsl_rl.storage import RolloutStorage

from rsl_rl_ext.config import ActorCfg
from rsl_rl_ext.models import ROAActorModel
from rsl_rl_ext.networks import AdaptationModule, PrivilegedEncoder, TwoHeadMLP
from rsl_rl_ext.storage import MultiStreamRolloutStorage

from .dummy_env import HEAD_SIZES, HEAD_SLICES, INIT_STD, NUM_ACTIONS, DummyEnv

OBS_GROUPS = {"actor": ["policy"], "critic": ["critic"], "encoder": ["privileged"], "adaptation": ["history"]}


def _actor(env: DummyEnv, **overrides: object) -> ROAActorModel:
    cfg = ActorCfg(head_sizes=HEAD_SIZES, init_std=INIT_STD).to_dict()
    cfg.pop("class_name")
    cfg.update(overrides)
    return ROAActorModel(env.get_observations(), OBS_GROUPS, "actor", env.num_actions, **cfg)


def test_two_head_mlp_layout_and_tanh() -> None:
    """Trunk [128], heads 2 x 128 -> 12 and 6, tanh outputs in head order; a head's output depends on its head only."""
    net = TwoHeadMLP(95, NUM_ACTIONS, head_sizes=HEAD_SIZES)
    assert [m.out_features for m in net.trunk if isinstance(m, torch.nn.Linear)] == [128]
    assert list(net.heads.keys()) == ["leg", "arm"]
    assert [m.out_features for m in net.heads["arm"] if isinstance(m, torch.nn.Linear)] == [128, 128, 6]
    x = 10.0 * torch.randn(7, 95)
    out = net(x)
    assert out.shape == (7, NUM_ACTIONS) and out.abs().max() <= 1.0
    arm_output_layer = [m for m in net.heads["arm"] if isinstance(m, torch.nn.Linear)][-1]
    with torch.no_grad():
        arm_output_layer.bias.add_(1.0)
    perturbed = net(x)
    torch.testing.assert_close(perturbed[:, HEAD_SLICES["leg"]], out[:, HEAD_SLICES["leg"]])
    assert not torch.allclose(perturbed[:, HEAD_SLICES["arm"]], out[:, HEAD_SLICES["arm"]])
    with pytest.raises(ValueError, match="sum to 18"):
        TwoHeadMLP(95, 17, head_sizes=HEAD_SIZES)


def test_encoder_and_adaptation_module_shapes() -> None:
    """mu: 24 -> 64 -> 20 with ELU on the output; phi: flatten 10 channels x 3 steps for T = 10, computed from T."""
    mu = PrivilegedEncoder(24)
    z = mu(torch.randn(5, 24))
    assert z.shape == (5, 20) and z.min() >= -1.0
    phi = AdaptationModule(75, 10)
    assert phi.flatten_dim == 30  # (10 - 4) // 2 + 1 = 4, then (4 - 2) // 1 + 1 = 3, x 10 channels
    assert phi(torch.randn(5, 10, 75)).shape == (5, 20)
    assert AdaptationModule(75, 20).flatten_dim == 10 * 8  # (20 - 4) // 2 + 1 = 9, 9 - 1 = 8
    with pytest.raises(ValueError, match="too short"):
        AdaptationModule(75, 3)


@pytest.mark.parametrize(("proprio", "privileged", "history"), [(75, 24, 10), (11, 5, 6)])
def test_actor_sizes_come_from_the_observations(proprio: int, privileged: int, history: int) -> None:
    """The same config builds actors for other observation widths; the latent source switches mu / phi."""
    env = DummyEnv(proprio_dim=proprio, privileged_dim=privileged, history_length=history)
    actor = _actor(env)
    obs = env.get_observations()
    assert actor.obs_dim == proprio and actor._get_latent_dim() == proprio + 20
    assert actor.encoder.input_dim == privileged and actor.adaptation_module.history_length == history

    mean_mu = actor(obs)
    torch.testing.assert_close(actor.get_latent(obs)[:, proprio:], actor.encoder_latent(obs))
    actor.latent_source = "adaptation"
    mean_phi = actor(obs)
    torch.testing.assert_close(actor.get_latent(obs)[:, proprio:], actor.adaptation_latent(obs))
    assert mean_mu.shape == mean_phi.shape == (env.num_envs, NUM_ACTIONS)
    assert not torch.allclose(mean_mu, mean_phi)

    phi_ids = {id(p) for p in actor.adaptation_parameters()}
    assert phi_ids and not phi_ids & {id(p) for p in actor.policy_parameters()}
    assert len(phi_ids) + len(actor.policy_parameters()) == len(list(actor.parameters()))


def test_actor_without_adaptation_and_bad_groups() -> None:
    """Expert actors have no phi and refuse the adaptation latent; a 2-D history group is rejected."""
    env = DummyEnv()
    expert = _actor(env, with_adaptation=False)
    assert not expert.has_adaptation and expert.adaptation_parameters() == []
    with pytest.raises(ValueError, match="no adaptation module"):
        expert.latent_source = "adaptation"
    with pytest.raises(ValueError, match="latent_source must be one of"):
        expert.latent_source = "phi"
    cfg = ActorCfg(head_sizes=HEAD_SIZES, init_std=INIT_STD).to_dict()
    cfg.pop("class_name")
    bad_groups = {**OBS_GROUPS, "adaptation": ["policy"]}
    with pytest.raises(ValueError, match="one history group of shape"):
        ROAActorModel(env.get_observations(), bad_groups, "actor", env.num_actions, **cfg)
    no_encoder = {k: v for k, v in OBS_GROUPS.items() if k != "encoder"}
    with pytest.raises(ValueError, match="observation set 'encoder'"):
        ROAActorModel(env.get_observations(), no_encoder, "actor", env.num_actions, **cfg)


def test_multi_stream_storage_shapes_and_mini_batches() -> None:
    """(T, N, K) rewards/values/returns/advantages, (T, N, H) log-probs; batches carry (B, K) and (B, H)."""
    env = DummyEnv(num_envs=4)
    obs = env.get_observations()
    storage = MultiStreamRolloutStorage(4, 3, obs, [NUM_ACTIONS])
    assert storage.rewards.shape == storage.values.shape == storage.advantages.shape == (3, 4, 2)
    assert storage.actions_log_prob.shape == (3, 4, 2) and storage.dones.shape == (3, 4, 1)
    for step in range(3):
        t = RolloutStorage.Transition()
        t.observations = obs
        t.actions = torch.randn(4, NUM_ACTIONS)
        t.rewards = torch.full((4, 2), float(step))
        t.values = torch.randn(4, 2)
        t.dones = torch.zeros(4)
        t.actions_log_prob = torch.randn(4, 2)
        t.distribution_params = (torch.randn(4, NUM_ACTIONS), torch.ones(4, NUM_ACTIONS))
        storage.add_transition(t)
    assert storage.rewards[:, 0, 0].tolist() == [0.0, 1.0, 2.0]
    batches = list(storage.mini_batch_generator(num_mini_batches=2, num_epochs=1))
    assert len(batches) == 2
    assert batches[0].values.shape == (6, 2) and batches[0].old_actions_log_prob.shape == (6, 2)
    assert batches[0].observations["history"].shape == (6, 10, 75)

    storage.clear()
    bad = RolloutStorage.Transition()
    bad.observations, bad.actions, bad.dones = obs, torch.zeros(4, NUM_ACTIONS), torch.zeros(4)
    bad.rewards, bad.values, bad.actions_log_prob = torch.zeros(4), torch.zeros(4, 2), torch.zeros(4, 2)
    with pytest.raises(ValueError, match="'rewards' must have shape \\(4, 2\\)"):
        storage.add_transition(bad)
    with pytest.raises(NotImplementedError):
        next(storage.recurrent_mini_batch_generator(1, 1))
