"""Task presets: each task's agent config, and the sizes of a run (envs, steps per env, iterations) on top of it.

:func:`paper_agent_cfg` and :func:`release_agent_cfg` are the learning side of the tasks ``widow_go1`` and
``widow_go1_release`` (the registry pairs them with the env configs of :mod:`legged_manip.tasks.widow_go1`).
``--preset cpu`` is a short run for 2 CPU cores (the default of ``python -m legged_manip.train``); ``--preset paper``
is the paper's 5000 envs x 40 steps x 10000 iterations, for a GPU.
"""

from __future__ import annotations

import dataclasses

from legged_manip.envs.config import EnvCfg
from legged_manip.validation import ConfigError
from rsl_rl_ext.config import PAPER_MIN_STD, RELEASE_MIN_STD, ActorCfg, AlgorithmCfg, RunnerCfg
from rsl_rl_ext.schedules import beta_ramp, paper_roa_lambda, release_roa_lambda

PRESETS = ("cpu", "paper")
"""The preset names (``--preset``)."""
PRESET_DEVICES = {"cpu": "cpu", "paper": "cuda:0"}
"""The default device of each preset (``--device`` overrides it)."""


def paper_agent_cfg() -> RunnerCfg:
    """The paper's agent (task ``widow_go1``): lambda = min(max((itr - 5000) / 5000, 0), 1), minimum std 0.2 on every
    action, 10000 iterations (supplementary sections 2, 4 and Table 1); beta as the reference code."""
    return RunnerCfg(
        max_iterations=10_000,
        experiment_name="widow_go1",
        algorithm=AlgorithmCfg(roa_lambda_schedule=paper_roa_lambda(), beta_schedule=beta_ramp()),
        actor=ActorCfg(min_std=PAPER_MIN_STD),
    )


def release_agent_cfg() -> RunnerCfg:
    """The reference code's agent (task ``widow_go1_release``): lambda 0 until 3000 then to 0.1 at 10000, the
    per-joint minimum std, 40000 iterations."""
    return RunnerCfg(
        max_iterations=40_000,
        experiment_name="widow_go1_release",
        algorithm=AlgorithmCfg(roa_lambda_schedule=release_roa_lambda(), beta_schedule=beta_ramp()),
        actor=ActorCfg(min_std=RELEASE_MIN_STD),
    )


def preset_cfgs(task: str, preset: str) -> tuple[EnvCfg, RunnerCfg]:
    """The env and agent configs of the registered ``task`` with ``preset`` applied."""
    from legged_manip.tasks.registry import get_task  # the registry imports this module's agent configs

    if preset not in PRESETS:
        raise ConfigError(f"preset: {preset!r} is not one of {list(PRESETS)}")
    spec = get_task(task)
    agent = spec.agent_cfg_factory()
    if preset == "paper":
        env = spec.env_cfg_factory(num_envs=5000, device=PRESET_DEVICES["paper"])
        agent = dataclasses.replace(agent, num_steps_per_env=40, max_iterations=10_000)
    else:
        env = spec.env_cfg_factory(num_envs=16, device=PRESET_DEVICES["cpu"])
        # A short run: 80 iterations of 16 envs x 24 steps (about 2 minutes on 2 cores);
        # the ROA alternation every 5 updates so both phases run.
        agent = dataclasses.replace(
            agent, num_steps_per_env=24, max_iterations=80, save_interval=20,
            algorithm=dataclasses.replace(agent.algorithm, adaptation_interval=5, num_mini_batches=2),
        )
    return env, agent
