"""Task registry: a name maps to an env-config factory, an agent-config factory and the env class."""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass

from legged_manip.envs.config import EnvCfg
from rsl_rl_ext.config import RunnerCfg


@dataclass(frozen=True)
class TaskSpec:
    """What a registered task is made of."""

    name: str
    env_cfg_factory: Callable[..., EnvCfg]
    """``factory(num_envs=..., device=...) -> EnvCfg``."""
    agent_cfg_factory: Callable[[], RunnerCfg]
    """``factory() -> RunnerCfg``."""
    description: str
    env_class: str = "legged_manip.envs.widow_go1_env:WidowGo1Env"
    """``module:Class`` of the env, imported when an env is built (configs load without the simulator)."""

    def make_env(self, env_cfg: EnvCfg):
        """Build this task's env class on ``env_cfg``."""
        module, _, name = self.env_class.partition(":")
        return getattr(importlib.import_module(module), name)(env_cfg)


_REGISTRY: dict[str, TaskSpec] = {}


def register_task(spec: TaskSpec) -> None:
    """Add a task; a name may be registered once."""
    if spec.name in _REGISTRY:
        raise ValueError(f"task {spec.name!r} is already registered")
    _REGISTRY[spec.name] = spec


def get_task(name: str) -> TaskSpec:
    """The task registered as ``name``; the error lists the registered names."""
    if name not in _REGISTRY:
        raise KeyError(f"unknown task {name!r}; registered tasks: {', '.join(sorted(_REGISTRY))}")
    return _REGISTRY[name]


def task_names() -> tuple[str, ...]:
    """Names of every registered task, sorted."""
    return tuple(sorted(_REGISTRY))


def make_env(env_cfg: EnvCfg, task: str = "widow_go1"):
    """Build the env class registered for ``task`` on ``env_cfg`` (imports the simulator lazily, so configs load
    without Warp)."""
    return get_task(task).make_env(env_cfg)


def _register_builtin() -> None:
    from legged_manip.tasks.widow_go1 import (
        paper_agent_cfg,
        release_agent_cfg,
        widow_go1_env_cfg,
        widow_go1_release_env_cfg,
    )

    register_task(TaskSpec("widow_go1", widow_go1_env_cfg, paper_agent_cfg,
                           "the paper's values (supplementary material); the default"))
    register_task(TaskSpec("widow_go1_release", widow_go1_release_env_cfg, release_agent_cfg,
                           "the authors' released code values"))


_register_builtin()
