"""Export of phi + policy: ONNX (onnxruntime parity, one file, metadata) and TorchScript (parity, metadata)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import onnx
import onnxruntime as ort
import pytest
import torch

from legged_manip.robot import widow_go1
from rsl_rl_ext.export import (
    PolicyMetadata,
    export_onnx,
    export_torchscript,
    read_onnx_metadata,
    read_torchscript_metadata,
)
from rsl_rl_ext.models import ROAActorModel
from rsl_rl_ext.runner import ROAOnPolicyRunner

from .dummy_env import DummyEnv
from .helpers import make_runner, small_agent_cfg

ROBOT = widow_go1()
"""The robot of the default task."""

LAYOUT = (("base_rp", 2), ("base_ang_vel", 3), ("dof_pos", 20), ("dof_vel", 20), ("last_action", 18),
          ("foot_contacts", 4), ("commands", 2), ("ee_goal_sphere", 3), ("ee_goal_orn", 3))
"""A 75-wide observation layout (the env side owns the real one)."""


def _metadata() -> PolicyMetadata:
    return PolicyMetadata(
        joint_names=ROBOT.actuated_joints,
        default_joint_pos=ROBOT.default_actuated_pos,
        action_delta_range=(0.45,) * ROBOT.num_leg_joints + (2.1, 1.0, 1.0, 2.1, 1.7, 2.1),
        dt=0.02,
        observation_layout=LAYOUT,
        extra={"task": "widow_go1"},
    )


@pytest.fixture(scope="module")
def trained() -> tuple[ROAActorModel, torch.Tensor, torch.Tensor, torch.Tensor]:
    """A briefly trained actor, a batch of observations and the PyTorch deployable actions."""
    runner = make_runner(small_agent_cfg("roa", adaptation_interval=2))
    runner.learn(2)
    policy = runner.get_inference_policy()
    env = DummyEnv(num_envs=5, seed=3)
    obs = env.get_observations()
    for _ in range(3):  # non-trivial histories
        obs = env.step(torch.randn(env.num_envs, env.num_actions))[0]
    with torch.no_grad():
        expected = policy(obs)
    return policy, obs["policy"], obs["history"], expected


def test_onnx_matches_pytorch_and_carries_metadata(trained: tuple, tmp_path: Path) -> None:
    """One .onnx file, inputs obs/history with a dynamic batch, output actions within 1e-5 of PyTorch."""
    policy, obs, history, expected = trained
    path = export_onnx(policy, tmp_path / "policy.onnx", _metadata())
    assert sorted(p.name for p in tmp_path.iterdir()) == ["policy.onnx"]

    session = ort.InferenceSession(str(path), providers=["CPUExecutionProvider"])
    assert [i.name for i in session.get_inputs()] == ["obs", "history"]
    assert [o.name for o in session.get_outputs()] == ["actions"]
    (actions,) = session.run(None, {"obs": obs.numpy(), "history": history.numpy()})
    np.testing.assert_allclose(actions, expected.numpy(), atol=1e-5, rtol=0)
    (single,) = session.run(None, {"obs": obs[:1].numpy(), "history": history[:1].numpy()})
    np.testing.assert_allclose(single, expected[:1].numpy(), atol=1e-5, rtol=0)

    meta = read_onnx_metadata(path)
    assert meta["joint_names"] == list(ROBOT.actuated_joints)
    assert meta["default_joint_pos"] == pytest.approx(list(ROBOT.default_actuated_pos))
    assert meta["dt"] == 0.02 and meta["task"] == "widow_go1"
    assert meta["observation_layout"][0] == ["base_rp", 2]
    assert meta["inputs"] == {"obs": [-1, 75], "history": [-1, 10, 75]} and meta["outputs"] == {"actions": [-1, 18]}
    assert meta["action_heads"] == {"leg": 12, "arm": 6}
    assert {p.key for p in onnx.load(str(path)).metadata_props} == set(meta)


@pytest.mark.filterwarnings("ignore:`torch.jit.load` is deprecated:DeprecationWarning")
def test_torchscript_matches_pytorch_and_carries_metadata(trained: tuple, tmp_path: Path) -> None:
    """The scripted module gives the same actions and keeps the metadata in _extra_files."""
    policy, obs, history, expected = trained
    path = export_torchscript(policy, tmp_path / "policy.pt", _metadata())
    loaded = torch.jit.load(str(path))
    with torch.no_grad():
        torch.testing.assert_close(loaded(obs, history), expected, atol=1e-6, rtol=0)
    meta = read_torchscript_metadata(path)
    assert meta == read_onnx_metadata(export_onnx(policy, tmp_path / "p.onnx", _metadata()))


def test_metadata_is_checked_against_the_policy(trained: tuple, tmp_path: Path) -> None:
    """A wrong joint count or observation width is refused; reserved keys cannot be overwritten."""
    policy = trained[0]
    meta = _metadata()
    with pytest.raises(ValueError, match="names 3 joints"):
        export_onnx(policy, tmp_path / "a.onnx", PolicyMetadata(
            joint_names=("a", "b", "c"), default_joint_pos=(0.0,) * 3, action_delta_range=(1.0,) * 3, dt=0.02,
            observation_layout=LAYOUT))
    with pytest.raises(ValueError, match="sums to 10"):
        export_onnx(policy, tmp_path / "b.onnx", PolicyMetadata(
            joint_names=meta.joint_names, default_joint_pos=meta.default_joint_pos,
            action_delta_range=meta.action_delta_range, dt=0.02, observation_layout=(("x", 10),)))
    with pytest.raises(ValueError, match="reserved"):
        export_onnx(policy, tmp_path / "c.onnx", {"inputs": "mine"})
    with pytest.raises(ValueError, match="default_joint_pos has 2 entries"):
        PolicyMetadata(joint_names=("a", "b", "c"), default_joint_pos=(0.0, 0.0), action_delta_range=(1.0,) * 3,
                       dt=0.02, observation_layout=())


def test_runner_exports(tmp_path: Path) -> None:
    """ROAOnPolicyRunner's export methods write the same deployable files."""
    runner = make_runner(small_agent_cfg(), runner_class=ROAOnPolicyRunner)
    runner.export_policy_to_onnx(str(tmp_path), metadata={"task": "widow_go1"})
    runner.export_policy_to_jit(str(tmp_path), metadata={"task": "widow_go1"})
    assert sorted(p.name for p in tmp_path.iterdir()) == ["policy.onnx", "policy.pt"]
    assert read_onnx_metadata(tmp_path / "policy.onnx")["task"] == "widow_go1"
    assert read_torchscript_metadata(tmp_path / "policy.pt")["task"] == "widow_go1"
