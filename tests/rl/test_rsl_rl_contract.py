"""The rsl-rl-lib internals rsl_rl_ext relies on. An upgrade that renames or reshapes any of them fails here first."""

from __future__ import annotations

import inspect
from importlib import metadata

import torch
from rsl_rl.algorithms import PPO
from rsl_rl.models import MLPModel
from rsl_rl.modules.distribution import GaussianDistribution
from rsl_rl.runners import OnPolicyRunner
from rsl_rl.storage import RolloutStorage
from rsl_rl.utils import resolve_obs_groups
from rsl_rl.utils.logger import Logger

from .dummy_env import DummyEnv

PINNED_VERSION = "6.1.0"


def _parameters(func: object) -> list[str]:
    return list(inspect.signature(func).parameters)  # type: ignore[arg-type]


def test_pinned_version() -> None:
    """rsl_rl_ext re-implements PPO.update of exactly this release."""
    assert metadata.version("rsl-rl-lib") == PINNED_VERSION


def test_storage_fields() -> None:
    """Transition and Batch field names, and the buffers MultiStreamRolloutStorage re-allocates."""
    transition = RolloutStorage.Transition()
    for name in ("observations", "actions", "rewards", "dones", "values", "actions_log_prob", "distribution_params",
                 "hidden_states"):
        assert hasattr(transition, name), name
    assert transition.hidden_states == (None, None)
    assert _parameters(RolloutStorage.Batch.__init__)[1:] == [
        "observations", "actions", "values", "advantages", "returns", "old_actions_log_prob",
        "old_distribution_params", "hidden_states", "masks", "privileged_actions", "dones",
    ]
    assert _parameters(RolloutStorage.__init__)[1:] == [
        "training_type", "num_envs", "num_transitions_per_env", "obs", "actions_shape", "device",
    ]
    storage = RolloutStorage("rl", 4, 3, DummyEnv(num_envs=4).get_observations(), [18])
    for name in ("rewards", "values", "returns", "advantages", "actions_log_prob"):
        assert getattr(storage, name).shape == (3, 4, 1), name
    for name in ("observations", "actions", "dones", "distribution_params", "step", "num_envs",
                 "num_transitions_per_env", "device"):
        assert hasattr(storage, name), name
    assert _parameters(RolloutStorage.mini_batch_generator)[1:] == ["num_mini_batches", "num_epochs"]


def test_model_and_distribution_hooks() -> None:
    """MLPModel's template methods and attributes, and GaussianDistribution's internals."""
    for name in ("get_latent", "_get_latent_dim", "_get_obs_dim", "update_normalization", "get_output_log_prob",
                 "as_jit", "as_onnx", "reset", "get_hidden_state"):
        assert callable(getattr(MLPModel, name)), name
    assert _parameters(MLPModel.__init__)[1:] == [
        "obs", "obs_groups", "obs_set", "output_dim", "hidden_dims", "activation", "obs_normalization",
        "network_cfg", "distribution_cfg",
    ]
    for name in ("output_distribution_params", "output_entropy", "output_std"):
        assert isinstance(inspect.getattr_static(MLPModel, name), property), name
    dist = GaussianDistribution(3)
    assert hasattr(dist, "std_param") and dist._distribution is None and dist.std_type == "scalar"
    assert _parameters(GaussianDistribution.__init__)[1:] == [
        "output_dim", "init_std", "std_range", "std_type", "learn_std",
    ]
    source = inspect.getsource(MLPModel.__init__)
    assert "network_class(self._get_latent_dim(), mlp_output_dim, **network_cfg)" in source


def test_ppo_and_runner_contract() -> None:
    """PPO attributes and method signatures, and the runner <-> algorithm calls of 6.x."""
    ppo_init = _parameters(PPO.__init__)
    for name in ("num_learning_epochs", "num_mini_batches", "clip_param", "gamma", "lam", "value_loss_coef",
                 "entropy_coef", "learning_rate", "max_grad_norm", "optimizer", "use_clipped_value_loss",
                 "schedule", "desired_kl", "normalize_advantage_per_mini_batch", "use_mixed_precision", "device",
                 "rnd_cfg", "symmetry_cfg", "multi_gpu_cfg", "grad_reduce_bucket_mb"):
        assert name in ppo_init, name
    assert _parameters(PPO.process_env_step)[1:] == ["obs", "rewards", "dones", "extras"]
    assert _parameters(PPO.load)[1:] == ["loaded_dict", "load_cfg", "strict"]
    assert _parameters(PPO.construct_algorithm) == ["obs", "env", "cfg", "device"]
    assert isinstance(inspect.getattr_static(PPO, "construct_algorithm"), staticmethod)
    learn = inspect.getsource(OnPolicyRunner.learn)
    for call in ("self.alg.act(obs)", "self.alg.process_env_step(obs, rewards, dones, extras)",
                 "self.alg.compute_returns(obs)", "loss_dict, stats_dict = self.alg.update()"):
        assert call in learn, call
    assert _parameters(Logger.process_env_step)[1:] == ["dones", "extras", "step_dict"]
    runner_init = inspect.getsource(OnPolicyRunner.__init__)
    assert "alg_class.construct_algorithm(obs, self.env, self.cfg, self.device)" in runner_init


def test_stock_ppo_runs_and_returns_loss_and_stats_dicts() -> None:
    """One iteration of stock PPO: update() returns (loss_dict, stats_dict); _raw_actor/transition exist."""
    torch.manual_seed(0)
    env = DummyEnv(num_envs=4)
    cfg = {
        "num_steps_per_env": 4,
        "save_interval": 100,
        "obs_groups": {"actor": ["policy"], "critic": ["critic"]},
        "algorithm": {"class_name": "PPO", "num_mini_batches": 2, "num_learning_epochs": 1},
        "actor": {"class_name": "MLPModel", "hidden_dims": [8], "distribution_cfg": {
            "class_name": "GaussianDistribution"}},
        "critic": {"class_name": "MLPModel", "hidden_dims": [8]},
    }
    runner = OnPolicyRunner(env, cfg, log_dir=None)
    alg = runner.alg
    for name in ("_raw_actor", "_raw_critic", "transition", "learning_rate", "gamma", "lam", "optimizer", "storage",
                 "is_multi_gpu", "gpu_world_size", "gpu_global_rank", "grad_reduce_bucket_mb", "clip_param"):
        assert hasattr(alg, name), name
    results: list[tuple] = []
    runner.iteration_callbacks.append(lambda r, it, losses, stats: results.append((losses, stats)))
    runner.learn(1)
    losses, stats = results[0]
    assert isinstance(losses, dict) and isinstance(stats, dict)
    assert {"value", "surrogate", "entropy"} <= set(losses)
    assert "Optimizer/learning_rate" in stats
    # The stock critic has one output: the reason construct_algorithm is overridden
    assert alg.critic(env.get_observations()).shape == (4, 1)


def test_resolve_obs_groups_checks_custom_sets() -> None:
    """Custom sets (encoder, adaptation) are validated against the observations."""
    obs = DummyEnv(num_envs=2).get_observations()
    groups = {"actor": ["policy"], "critic": ["critic"], "encoder": ["privileged"], "adaptation": ["history"]}
    assert resolve_obs_groups(obs, dict(groups), ["actor", "critic"]) == groups
    try:
        resolve_obs_groups(obs, {**groups, "encoder": ["missing"]}, ["actor", "critic"])
    except ValueError as err:
        assert "missing" in str(err)
    else:
        raise AssertionError("resolve_obs_groups no longer validates custom observation sets")
