"""End to end with the stock OnPolicyRunner on a DummyEnv: both ROA phases, checkpoints, resume and the modes."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
import torch

from rsl_rl_ext.algorithm import MixedAdvantageROAPPO, RewardStreamError
from rsl_rl_ext.layout import STREAMS

from .dummy_env import DummyEnv
from .helpers import make_runner, small_agent_cfg


def _snapshot(params: list[torch.nn.Parameter]) -> list[torch.Tensor]:
    return [p.detach().clone() for p in params]


def _changed(before: list[torch.Tensor], params: list[torch.nn.Parameter]) -> bool:
    return any(not torch.equal(b, p.detach()) for b, p in zip(before, params, strict=True))


def _record(runner: object) -> list[tuple[dict, dict]]:
    """Collect (loss_dict, stats_dict) of every iteration."""
    results: list[tuple[dict, dict]] = []
    runner.iteration_callbacks.append(lambda r, it, losses, stats: results.append((losses, stats)))  # type: ignore
    return results


def test_roa_phases_update_only_their_parameters() -> None:
    """H = 2 over 5 iterations: updates 0, 2, 4 roll out with phi and move only phi; 1, 3 roll out with mu and move
    only the policy, mu and the critic."""
    env = DummyEnv()
    runner = make_runner(small_agent_cfg("roa", adaptation_interval=2), env)
    alg: MixedAdvantageROAPPO = runner.alg  # type: ignore[assignment]
    actor = alg._raw_actor
    phi_params = actor.adaptation_parameters()
    main_params = alg._policy_parameters()
    mu_params = list(actor.encoder.parameters())
    critic_params = list(alg._raw_critic.parameters())
    assert {id(p) for g in alg.optimizer.param_groups for p in g["params"]} == {id(p) for p in main_params}
    assert {id(p) for g in alg.adaptation_optimizer.param_groups for p in g["params"]} == {id(p) for p in phi_params}

    # Record the latent source of every rollout step
    sources: list[str] = []
    env_step = env.step

    def step(actions: torch.Tensor) -> tuple:
        sources.append(actor.latent_source)
        return env_step(actions)

    env.step = step  # type: ignore[method-assign]

    phases: list[tuple[bool, bool, bool, bool]] = []
    snapshots = {"phi": _snapshot(phi_params), "main": _snapshot(main_params), "mu": _snapshot(mu_params),
                 "critic": _snapshot(critic_params)}

    def check(r: object, it: int, losses: dict, stats: dict) -> None:
        phases.append((
            _changed(snapshots["phi"], phi_params),
            _changed(snapshots["main"], main_params),
            _changed(snapshots["mu"], mu_params),
            _changed(snapshots["critic"], critic_params),
        ))
        snapshots.update(phi=_snapshot(phi_params), main=_snapshot(main_params), mu=_snapshot(mu_params),
                         critic=_snapshot(critic_params))

    runner.iteration_callbacks.append(check)
    results = _record(runner)
    runner.learn(5)

    adaptation = [True, False, True, False, True]
    assert [bool(stats["ROA/is_adaptation_iteration"]) for _, stats in results] == adaptation
    # (phi changed, main changed, mu changed, critic changed) per update
    assert phases == [(a, not a, not a, not a) for a in adaptation]
    steps = runner.cfg["num_steps_per_env"]
    assert sources == [("adaptation" if a else "encoder") for a in adaptation for _ in range(steps)]
    assert alg.num_updates == 5

    # Losses per phase are finite; beta and lambda follow the schedules (k / 4, clipped)
    for k, (losses, stats) in enumerate(results):
        expected_keys = {"adaptation"} if adaptation[k] else {"surrogate", "value", "entropy", "roa_regulariser"}
        assert set(losses) == expected_keys
        assert all(math.isfinite(v) for v in losses.values())
        assert all(math.isfinite(v) for v in stats.values())
        assert stats["ROA/beta"] == pytest.approx(min(k / 4, 1.0))
        assert stats["ROA/lambda"] == pytest.approx(min(k / 4, 1.0))
        assert stats["ROA/num_updates"] == k
        assert {"Model/mean_std_leg", "Model/mean_std_arm", "Model/mean_policy_std"} <= set(stats)
    assert bool((actor.distribution.current_std >= actor.distribution.min_std).all())


def test_eval_mode_switches_to_the_adaptation_latent() -> None:
    """get_inference_policy() gives the deployable phi path; train_mode() returns to the phase's latent."""
    runner = make_runner(small_agent_cfg("roa", adaptation_interval=3))
    alg: MixedAdvantageROAPPO = runner.alg  # type: ignore[assignment]
    runner.learn(2)  # updates 0 (adaptation) and 1 (policy): the next update, 2, is a policy update
    policy = runner.get_inference_policy()
    assert policy.latent_source == "adaptation"
    obs = runner.env.get_observations()
    with torch.no_grad():
        torch.testing.assert_close(policy(obs), policy.as_jit()(obs["policy"], obs["history"]))
    alg.train_mode()
    assert policy.latent_source == "encoder"


def test_checkpoint_round_trip_and_resume_continue_the_schedules(tmp_path: Path) -> None:
    """Save after 3 updates; a fresh runner loads it strictly, restores num_updates, and continues phases and beta."""
    cfg = small_agent_cfg("roa", adaptation_interval=2)
    first = make_runner(cfg)
    first.learn(3)
    path = tmp_path / "model_2.pt"
    first.save(str(path))

    saved = torch.load(path, weights_only=False)
    assert saved["num_updates"] == 3 and saved["iter"] == 2 and saved["roa_mode"] == "roa"
    assert saved["adaptation_optimizer_state_dict"]["state"]

    torch.manual_seed(123)
    second = make_runner(cfg)
    second.load(str(path), strict=True)
    a: MixedAdvantageROAPPO = first.alg  # type: ignore[assignment]
    b: MixedAdvantageROAPPO = second.alg  # type: ignore[assignment]
    assert b.num_updates == 3 and second.current_learning_iteration == 2
    for key, value in a._raw_actor.state_dict().items():
        torch.testing.assert_close(b._raw_actor.state_dict()[key], value)
    for key, value in a._raw_critic.state_dict().items():
        torch.testing.assert_close(b._raw_critic.state_dict()[key], value)
    torch.testing.assert_close(
        b.adaptation_optimizer.state_dict()["state"][0]["exp_avg"],
        a.adaptation_optimizer.state_dict()["state"][0]["exp_avg"],
    )
    assert b.adaptation_optimizer.state_dict()["state"][0]["step"] == a.adaptation_optimizer.state_dict()["state"][0][
        "step"
    ]

    results = _record(second)
    second.learn(2)  # iterations 3 and 4
    assert second.current_learning_iteration == 4 and b.num_updates == 5
    assert [bool(s["ROA/is_adaptation_iteration"]) for _, s in results] == [False, True]
    assert [s["ROA/beta"] for _, s in results] == pytest.approx([0.75, 1.0])
    assert [s["ROA/num_updates"] for _, s in results] == [3, 4]

    # A checkpoint without the ROA entries loads only non-strictly
    del saved["num_updates"]
    stale = tmp_path / "stale.pt"
    torch.save(saved, stale)
    with pytest.raises(KeyError, match="num_updates"):
        make_runner(cfg).load(str(stale), strict=True)


def test_expert_mode_has_no_adaptation_phase() -> None:
    """expert: no phi, every update is a PPO update with mu, lambda 0, eval keeps mu."""
    runner = make_runner(small_agent_cfg("expert", adaptation_interval=2))
    alg: MixedAdvantageROAPPO = runner.alg  # type: ignore[assignment]
    assert not alg._raw_actor.has_adaptation and alg.adaptation_optimizer is None
    results = _record(runner)
    runner.learn(3)
    assert [s["ROA/is_adaptation_iteration"] for _, s in results] == [0.0, 0.0, 0.0]
    assert [s["ROA/lambda"] for _, s in results] == [0.0, 0.0, 0.0]
    assert all(set(losses) == {"surrogate", "value", "entropy"} for losses, _ in results)
    assert runner.get_inference_policy().latent_source == "encoder"
    with pytest.raises(ValueError, match="expert-mode actor"):
        alg._raw_actor.as_onnx()


def test_rma_mode_alternates_with_lambda_zero() -> None:
    """rma: the same phases as roa, lambda forced to 0 (the regulariser is only logged)."""
    runner = make_runner(small_agent_cfg("rma", adaptation_interval=2))
    results = _record(runner)
    runner.learn(4)
    assert [bool(s["ROA/is_adaptation_iteration"]) for _, s in results] == [True, False, True, False]
    assert [s["ROA/lambda"] for _, s in results] == [0.0, 0.0, 0.0, 0.0]
    assert all(math.isfinite(v) for losses, _ in results for v in losses.values())


@pytest.mark.parametrize(
    "overrides",
    [{"mixing": False}, {"advantage_normalization": "per_stream"}, {"normalize_advantage_per_mini_batch": True},
     {"schedule": "adaptive", "desired_kl": 0.01}],
)
def test_variants_run(overrides: dict) -> None:
    """No-mixing, per-stream and per-mini-batch normalisation, and the adaptive lr all train with finite losses."""
    runner = make_runner(small_agent_cfg("roa", adaptation_interval=2, **overrides))
    results = _record(runner)
    runner.learn(2)
    assert all(math.isfinite(v) for losses, _ in results for v in losses.values())


class _ReverseMirror:
    """A mirror for the DummyEnv: every group and the actions reversed, every other entry negated."""

    @staticmethod
    def _flip(x: torch.Tensor) -> torch.Tensor:
        sign = torch.ones(x.shape[-1])
        sign[1::2] = -1.0
        return x.flip(-1) * sign

    def observations(self, obs):
        return obs.apply(self._flip)

    def actions(self, actions: torch.Tensor) -> torch.Tensor:
        return self._flip(actions)


def test_mirror_loss_trains_the_policy_toward_its_mirror() -> None:
    """With the env's mirror and a large weight, the policy's mirror gap on fixed observations ends below that of the
    same training without the loss, and the logged loss falls; without the weight it is not computed; a weight
    without an env mirror is refused with the reason."""
    from rsl_rl_ext.losses import mirror_loss

    probe = DummyEnv(num_envs=64, seed=5).get_observations()
    mirror = _ReverseMirror()

    def trained_gap(coef: float) -> tuple[float, list[dict]]:
        env = DummyEnv()
        env.mirror = mirror  # type: ignore[attr-defined]
        runner = make_runner(small_agent_cfg("expert", mirror_loss_coef=coef), env)
        results = _record(runner)
        runner.learn(8)
        actor = runner.alg.get_policy()
        with torch.no_grad():
            gap = float(mirror_loss(actor(mirror.observations(probe)), mirror.actions(actor(probe))))
        return gap, [r[0] for r in results]

    with_loss, logged = trained_gap(50.0)
    without, plain = trained_gap(0.0)
    print(f"mirror gap after 8 updates: {with_loss:.4g} with the loss, {without:.4g} without")
    assert with_loss < 0.5 * without
    assert logged[-1]["mirror"] < logged[0]["mirror"]
    assert "mirror" not in plain[0]
    with pytest.raises(ValueError, match="needs the env's mirror"):
        make_runner(small_agent_cfg("expert", mirror_loss_coef=1.0), DummyEnv())


def test_missing_or_nonfinite_reward_streams_raise() -> None:
    """A clear error when extras['reward_streams'] is missing or holds NaN."""
    runner = make_runner(small_agent_cfg(), DummyEnv(emit_streams=False))
    with pytest.raises(RewardStreamError, match="reward_streams"):
        runner.learn(1)

    env = DummyEnv()
    env_step = env.step

    def nan_step(actions: torch.Tensor) -> tuple:
        obs, rewards, dones, extras = env_step(actions)
        extras["reward_streams"][0, STREAMS.index("loco")] = float("nan")
        return obs, rewards, dones, extras

    env.step = nan_step  # type: ignore[method-assign]
    with pytest.raises(RewardStreamError, match="\\['loco'\\]"):
        make_runner(small_agent_cfg(), env).learn(1)


def test_construct_algorithm_rejects_extensions_and_missing_sets() -> None:
    """RND / symmetry configs and an incomplete obs_groups are refused with the key named."""
    env = DummyEnv()
    cfg = small_agent_cfg().to_rsl_rl_dict()
    cfg["algorithm"]["rnd_cfg"] = {"weight": 1.0}
    cfg["multi_gpu"] = None
    with pytest.raises(ValueError, match="rnd_cfg"):
        MixedAdvantageROAPPO.construct_algorithm(env.get_observations(), env, cfg, "cpu")
    cfg = small_agent_cfg().to_rsl_rl_dict()
    cfg["algorithm"]["symmetry_cfg"] = {"use_data_augmentation": True}
    with pytest.raises(ValueError, match="symmetry_cfg"):
        MixedAdvantageROAPPO.construct_algorithm(env.get_observations(), env, cfg, "cpu")
    cfg = small_agent_cfg().to_rsl_rl_dict()
    del cfg["obs_groups"]["adaptation"]
    with pytest.raises(ValueError, match="missing \\['adaptation'\\]"):
        MixedAdvantageROAPPO.construct_algorithm(env.get_observations(), env, cfg, "cpu")


@pytest.mark.parametrize(("key", "value", "message"), [
    ("mode", "teacher", r"^--agent\.algorithm\.mode: 'teacher' is not one of"),
    ("adaptation_interval", 0, r"^--agent\.algorithm\.adaptation-interval"),
    ("adaptation_interval", 2.5, r"^--agent\.algorithm\.adaptation-interval"),
    ("advantage_normalization", "per-batch", r"^--agent\.algorithm\.advantage-normalization"),
])
def test_plain_dict_runner_is_checked_against_the_declared_bounds(key: str, value: object, message: str) -> None:
    """A runner built from a plain rsl-rl dict (no typed config) meets the bounds declared on AlgorithmCfg, with
    the typed config's flag in the message."""
    env = DummyEnv()
    cfg = small_agent_cfg().to_rsl_rl_dict()
    cfg["algorithm"][key] = value
    cfg["multi_gpu"] = None
    with pytest.raises(ValueError, match=message):
        MixedAdvantageROAPPO.construct_algorithm(env.get_observations(), env, cfg, "cpu")
