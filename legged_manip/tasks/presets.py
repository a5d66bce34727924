"""Presets: the sizes of a run (envs, steps per env, iterations) on top of a registered task's configs.

``--preset cpu`` is a short run for 2 CPU cores on Newton (a pipeline check, the default of ``python -m
legged_manip.train`` where CUDA is available); ``--preset paper`` is the paper's 5000 envs x 40 steps x 10000
iterations, for a GPU; ``--preset cpu-mujoco`` (the default without CUDA) learns on a machine without a GPU: the MuJoCo
C backend on CPU threads, 256 envs x 40 steps, flat ground, the task's reward streams (the loco stream clipped at 0, the
penalties ramped in), per-stream advantage normalization and rsl-rl's adaptive learning rate (1e-3, desired KL 0.01),
3000 iterations (about 3e7 samples). With the reference code's streams instead (none clipped, full penalties from the
start) the per-step loco reward is negative and the policy learns to end its episodes: 13.7 -> 5.2 steps in 33
iterations of this preset (``docs/results.md``).
"""

from __future__ import annotations

import dataclasses

from confcheck import ConfigError
from legged_manip.envs.config import EnvCfg
from legged_manip.tasks.registry import get_task
from rsl_rl_ext.config import RunnerCfg

PRESETS = ("cpu", "paper", "cpu-mujoco")
"""The preset names (``--preset``)."""
PRESET_DEVICES = {"cpu": "cpu", "paper": "cuda:0", "cpu-mujoco": "cpu"}
"""The default device of each preset (``--device`` overrides it)."""


def preset_cfgs(task: str, preset: str) -> tuple[EnvCfg, RunnerCfg]:
    """The env and agent configs of the registered ``task`` with ``preset`` applied."""
    if preset not in PRESETS:
        raise ConfigError(f"preset: {preset!r} is not one of {list(PRESETS)}")
    spec = get_task(task)
    agent = spec.agent_cfg_factory()
    if preset == "paper":
        env = spec.env_cfg_factory(num_envs=5000, device=PRESET_DEVICES["paper"])
        agent = dataclasses.replace(agent, num_steps_per_env=40, max_iterations=10_000)
    elif preset == "cpu-mujoco":
        env = spec.env_cfg_factory(num_envs=256, device="cpu")
        terrain = dataclasses.replace(env.sim.terrain, kind="flat")
        env = dataclasses.replace(env, sim=dataclasses.replace(env.sim, backend="mujoco", terrain=terrain))
        algorithm = dataclasses.replace(agent.algorithm, advantage_normalization="per_stream", schedule="adaptive",
                                        desired_kl=0.01, learning_rate=1e-3)
        agent = dataclasses.replace(agent, num_steps_per_env=40, max_iterations=3000, save_interval=50,
                                    algorithm=algorithm)
    else:
        env = spec.env_cfg_factory(num_envs=16, device=PRESET_DEVICES["cpu"])
        # A short run: 80 iterations of 16 envs x 24 steps (minutes on 2 cores; docs/performance.md);
        # the ROA alternation every 5 updates so both phases run.
        agent = dataclasses.replace(
            agent, num_steps_per_env=24, max_iterations=80, save_interval=20,
            algorithm=dataclasses.replace(agent.algorithm, adaptation_interval=5, num_mini_batches=2),
        )
    return env, agent
