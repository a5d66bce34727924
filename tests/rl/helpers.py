"""Small agent configs and runner helpers shared by the end-to-end tests."""

from __future__ import annotations

import dataclasses

import torch
from rsl_rl.runners import OnPolicyRunner

from legged_manip.tasks.widow_go1 import paper_agent_cfg
from rsl_rl_ext.config import RunnerCfg
from rsl_rl_ext.schedules import LinearSchedule

from .dummy_env import DummyEnv


def small_agent_cfg(mode: str = "roa", adaptation_interval: int = 2, **algorithm_overrides: object) -> RunnerCfg:
    """The paper's agent shrunk for CPU tests: 8 steps per env, 2 mini-batches, short schedules that start at 0.

    beta goes 0 -> 1 over 4 updates and lambda 0 -> 1 over 4 updates from update 0, so both are visible in 5
    iterations.
    """
    base = paper_agent_cfg()
    algorithm = dataclasses.replace(
        base.algorithm,
        mode=mode,
        adaptation_interval=adaptation_interval,
        num_mini_batches=2,
        num_learning_epochs=2,
        adaptation_num_mini_batches=2,
        adaptation_num_learning_epochs=2,
        beta_schedule=LinearSchedule(start=0.0, end=1.0, begin_step=0, duration=4),
        roa_lambda_schedule=LinearSchedule(start=0.0, end=1.0, begin_step=0, duration=4),
        **algorithm_overrides,
    )
    return dataclasses.replace(base, num_steps_per_env=8, save_interval=100, algorithm=algorithm)


def make_runner(
    cfg: RunnerCfg, env: DummyEnv | None = None, log_dir: str | None = None, runner_class: type = OnPolicyRunner
) -> OnPolicyRunner:
    """A seeded runner on a fresh DummyEnv (or ``env``)."""
    torch.manual_seed(0)
    return runner_class(env or DummyEnv(), cfg.to_rsl_rl_dict(), log_dir=log_dir, device="cpu")
