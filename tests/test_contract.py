"""The contract between task and learner (``rsl_rl_ext.layout``): one definition, both sides agree with it, and the
learner is a package of its own."""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from pathlib import Path

import pytest

from legged_manip.robot import widow_go1
from legged_manip.tasks import registry
from rsl_rl_ext import layout
from rsl_rl_ext.config import default_obs_groups

ROBOT = widow_go1()
"""The robot of the default task."""

REPO = Path(__file__).resolve().parents[1]


def _imported_modules(path: Path) -> set[str]:
    names: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
    return names


def test_the_learner_imports_nothing_from_the_task_package() -> None:
    """No module of ``rsl_rl_ext`` names ``legged_manip`` in an import, and importing all of them loads none."""
    files = sorted((REPO / "rsl_rl_ext").glob("*.py"))
    offenders = {f.name: sorted(m for m in _imported_modules(f) if m.split(".")[0] == "legged_manip") for f in files}
    assert not {k: v for k, v in offenders.items() if v}
    modules = [f"rsl_rl_ext.{f.stem}" for f in files if f.stem != "__init__"]
    code = ("import importlib, json, sys\n"
            f"for m in {modules!r}: importlib.import_module(m)\n"
            "print(json.dumps(sorted(m for m in sys.modules if m.split('.')[0] == 'legged_manip')))")
    out = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, timeout=120,
                         check=True)
    assert json.loads(out.stdout.strip().splitlines()[-1]) == []


def test_the_robot_description_matches_the_head_split() -> None:
    """The task's heads are its robot's: legs then arm in policy order, [0.8, 1, 1] per leg's hip, thigh, calf."""
    from legged_manip.tasks import widow_go1 as task

    slices = dict(zip(layout.HEADS, layout.head_slices(task.HEAD_SIZES), strict=True))
    assert {"leg": ROBOT.leg_slice, "arm": ROBOT.arm_slice} == slices
    assert sum(task.HEAD_SIZES) == ROBOT.num_actuated == 18
    assert ROBOT.leg_joint_kinds == ("hip", "thigh", "calf")
    assert task.REFERENCE_INIT_STD[ROBOT.leg_slice] == (0.8, 1.0, 1.0) * len(ROBOT.legs)
    assert task.REFERENCE_INIT_STD[ROBOT.arm_slice] == (1.0,) * ROBOT.num_arm_joints
    actor = task.paper_agent_cfg().actor
    assert (actor.head_sizes, actor.init_std) == (task.HEAD_SIZES, task.REFERENCE_INIT_STD)


def test_the_task_side_uses_the_contract_names() -> None:
    """The env's reward streams are the learner's, and the runner's observation sets name only env groups."""
    from legged_manip.envs import rewards

    assert rewards.STREAMS is layout.STREAMS
    assert {g for groups in default_obs_groups().values() for g in groups} == set(layout.OBS_GROUPS)


class _FakeEnv:
    def __init__(self, cfg: object) -> None:
        self.cfg = cfg


def test_the_registry_builds_the_registered_env_class(monkeypatch: pytest.MonkeyPatch) -> None:
    """``make_env`` builds the class a task registered (``module:Class``), not a hard-coded one."""
    spec = registry.TaskSpec("fake_task", lambda **kw: None, lambda: None, "a test task",
                             env_class=f"{__name__}:_FakeEnv")
    monkeypatch.setitem(registry._REGISTRY, "fake_task", spec)
    env = registry.make_env("the config", task="fake_task")
    assert isinstance(env, _FakeEnv) and env.cfg == "the config"
    assert registry.get_task("widow_go1").env_class == "legged_manip.envs.widow_go1_env:WidowGo1Env"
