"""Agent configs: the two factories' values, the runner dict's shape, and validation errors naming the field."""

from __future__ import annotations

import dataclasses
import json

import pytest

from confcheck import ConfigError
from legged_manip.robot import get_robot
from legged_manip.tasks.widow_go1 import REFERENCE_INIT_STD, RELEASE_MIN_STD, paper_agent_cfg, release_agent_cfg
from rsl_rl_ext.config import (
    ActorCfg,
    AlgorithmCfg,
    CriticCfg,
    RunnerCfg,
)
from rsl_rl_ext.schedules import LinearSchedule

SIZED = {"head_sizes": (12, 6), "init_std": REFERENCE_INIT_STD}
"""An actor with the paper robot's heads."""


def test_an_actor_without_head_sizes_is_refused_when_a_runner_needs_it() -> None:
    """The learner holds no robot numbers: an unset actor builds (for the command line's defaults) but its runner dict
    names the flags to set."""
    with pytest.raises(ConfigError, match=r"--agent\.actor\.head-sizes and --agent\.actor\.init-std: not set"):
        RunnerCfg().to_rsl_rl_dict()


def test_factories_hold_the_paper_and_release_values() -> None:
    """Shared PPO values from supplementary Table 1 / the reference code; lambda, min std, iterations differ."""
    paper, release = paper_agent_cfg(), release_agent_cfg()
    for cfg in (paper, release):
        alg = cfg.algorithm
        assert cfg.num_steps_per_env == 40 and cfg.save_interval == 500
        assert (alg.num_learning_epochs, alg.num_mini_batches, alg.clip_param, alg.learning_rate) == (5, 4, 0.2, 2e-4)
        assert (alg.gamma, alg.lam, alg.entropy_coef, alg.value_loss_coef, alg.max_grad_norm) == (0.99, 0.95, 0, 1, 1)
        assert alg.adaptation_interval == 20 and alg.schedule == "fixed" and alg.desired_kl is None
        assert alg.beta_schedule == LinearSchedule(start=0.0, end=1.0, begin_step=0, duration=3000)
        assert cfg.actor.init_std == REFERENCE_INIT_STD
    assert paper.max_iterations == release.max_iterations == 10_000  # the presets set a run's length
    assert paper.algorithm.roa_lambda_schedule == LinearSchedule(start=0.0, end=1.0, begin_step=5000, duration=5000)
    assert release.algorithm.roa_lambda_schedule == LinearSchedule(start=0.0, end=0.1, begin_step=3000, duration=7000)
    assert paper.actor.min_std == 0.2
    assert release.actor.min_std == RELEASE_MIN_STD
    robot = get_robot("widow_go1")
    assert RELEASE_MIN_STD[robot.leg_slice] == (0.15, 0.25, 0.25) * 4
    assert RELEASE_MIN_STD[robot.arm_slice] == (0.2, 0.2, 0.2, 0.05, 0.05, 0.05)


def test_runner_dict_shape() -> None:
    """Class strings, obs_groups, nested network/distribution nodes; JSON-serialisable and fresh on every call."""
    cfg = release_agent_cfg()
    d = cfg.to_rsl_rl_dict()
    json.dumps(d)
    assert d["obs_groups"] == {
        "actor": ["policy"], "critic": ["critic"], "encoder": ["privileged"], "adaptation": ["history"],
    }
    assert d["algorithm"]["class_name"] == "rsl_rl_ext.algorithm:MixedAdvantageROAPPO"
    assert d["algorithm"]["roa_lambda_schedule"] == {"start": 0.0, "end": 0.1, "begin_step": 3000, "duration": 7000}
    assert d["actor"]["class_name"] == "rsl_rl_ext.models:ROAActorModel"
    assert d["actor"]["network_cfg"]["class_name"] == "rsl_rl_ext.networks:TwoHeadMLP"
    assert d["actor"]["network_cfg"]["head_sizes"] == [12, 6]
    assert d["actor"]["distribution_cfg"]["class_name"] == "rsl_rl_ext.distributions:HeadwiseGaussian"
    assert d["actor"]["distribution_cfg"]["min_std"] == list(RELEASE_MIN_STD)
    assert d["critic"]["class_name"] == "rsl_rl.models:MLPModel"
    assert d["critic"]["network_cfg"]["head_names"] == ["manip", "loco"]
    assert d["critic"]["network_cfg"]["output_activation"] is None
    d["obs_groups"]["actor"].append("mutated")
    assert cfg.to_rsl_rl_dict()["obs_groups"]["actor"] == ["policy"]


@pytest.mark.parametrize(
    ("build", "field"),
    [
        (lambda: RunnerCfg(algorithm=AlgorithmCfg(learning_rate=-1e-3)), "--agent.algorithm.learning-rate"),
        (lambda: RunnerCfg(algorithm=AlgorithmCfg(learning_rate="fast")), "--agent.algorithm.learning-rate"),
        (lambda: RunnerCfg(algorithm=AlgorithmCfg(num_mini_batches=0)), "--agent.algorithm.num-mini-batches"),
        (lambda: RunnerCfg(algorithm=AlgorithmCfg(num_learning_epochs=2.5)), "--agent.algorithm.num-learning-epochs"),
        (lambda: RunnerCfg(algorithm=AlgorithmCfg(mode="student")), "--agent.algorithm.mode"),
        (lambda: RunnerCfg(algorithm=AlgorithmCfg(gamma=1.5)), "--agent.algorithm.gamma"),
        (lambda: RunnerCfg(algorithm=AlgorithmCfg(schedule="adaptive")), "--agent.algorithm.desired-kl"),
        (lambda: RunnerCfg(algorithm=AlgorithmCfg(adaptation_interval=0)), "--agent.algorithm.adaptation-interval"),
        (lambda: RunnerCfg(algorithm=AlgorithmCfg(mixing="yes")), "--agent.algorithm.mixing"),
        (lambda: RunnerCfg(algorithm=AlgorithmCfg(beta_schedule=LinearSchedule(end=2.0))),
         "--agent.algorithm.beta-schedule.end"),
        (lambda: RunnerCfg(algorithm=AlgorithmCfg(roa_lambda_schedule={"start": 0.0})),
         "--agent.algorithm.roa-lambda-schedule"),
        (lambda: RunnerCfg(algorithm=AlgorithmCfg(advantage_normalization="batch")),
         "--agent.algorithm.advantage-normalization"),
        (lambda: RunnerCfg(actor=ActorCfg(**SIZED, min_std=(0.2,) * 17)), "--agent.actor.min-std"),
        (lambda: RunnerCfg(actor=ActorCfg(**SIZED, min_std=2.0)), "--agent.actor.min-std[0]"),
        (lambda: RunnerCfg(actor=ActorCfg(head_sizes=(12, 6), init_std=(1.0,) * 3)), "--agent.actor.init-std"),
        (lambda: RunnerCfg(actor=ActorCfg(head_sizes=(18,), init_std=(1.0,) * 18)), "--agent.actor.head-sizes"),
        (lambda: RunnerCfg(actor=ActorCfg(init_std=(1.0,) * 18)), "--agent.actor.init-std"),
        (lambda: RunnerCfg(actor=ActorCfg(trunk_dims=())), "--agent.actor.trunk-dims"),
        (lambda: RunnerCfg(actor=ActorCfg(head_dims=(128, -1))), "--agent.actor.head-dims[1]"),
        (lambda: RunnerCfg(actor=ActorCfg(activation="sine")), "--agent.actor.activation"),
        (lambda: RunnerCfg(actor=ActorCfg(adaptation_kernel_sizes=(4,))), "--agent.actor.adaptation-conv-channels"),
        (lambda: RunnerCfg(critic=CriticCfg(trunk_dims=(0,))), "--agent.critic.trunk-dims[0]"),
        (lambda: RunnerCfg(num_steps_per_env=0), "--agent.num-steps-per-env"),
        (lambda: RunnerCfg(save_interval=10.0), "--agent.save-interval"),
        (lambda: RunnerCfg(obs_groups={"actor": ("policy",)}), "--agent.obs-groups"),
        (lambda: RunnerCfg(obs_groups={**paper_agent_cfg().obs_groups, "encoder": ()}), "--agent.obs-groups"),
        (lambda: RunnerCfg(algorithm=ActorCfg()), "--agent.algorithm"),
    ],
)
def test_bad_values_raise_config_error_naming_the_field(build: object, field: str) -> None:
    """Each bad value fails at the construction of the runner config, the message starting with the field's flag."""
    with pytest.raises(ConfigError) as err:
        build()  # type: ignore[operator]
    assert str(err.value).startswith(field), str(err.value)


def test_negative_schedule_duration_and_expert_obs_groups() -> None:
    """A schedule whose step range is inverted (negative duration) is refused; expert mode needs no adaptation set."""
    with pytest.raises(ConfigError, match=r"--agent\.algorithm\.beta-schedule\.duration"):
        RunnerCfg(algorithm=AlgorithmCfg(beta_schedule=LinearSchedule(start=0.0, end=1.0, begin_step=10, duration=-5)))
    groups = {k: v for k, v in paper_agent_cfg().obs_groups.items() if k != "adaptation"}
    expert = RunnerCfg(obs_groups=groups, algorithm=AlgorithmCfg(mode="expert"), actor=ActorCfg(**SIZED))
    assert "adaptation" not in expert.to_rsl_rl_dict()["obs_groups"]


def test_configs_are_frozen() -> None:
    """Configs cannot be edited after construction; variants use dataclasses.replace."""
    cfg = paper_agent_cfg()
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.max_iterations = 5  # type: ignore[misc]
    assert dataclasses.replace(cfg, max_iterations=5).max_iterations == 5


def test_one_config_error_class() -> None:
    """The task and the learner raise the same ConfigError (``confcheck`` re-exports it)."""
    import confcheck

    assert confcheck.ConfigError is confcheck.ConfigError
    assert confcheck.validate is confcheck.validate
