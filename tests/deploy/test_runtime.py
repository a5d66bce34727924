"""The policy runtime: s_t assembly, history, last action, targets, and both export formats."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from legged_manip.deploy.layout import deploy_layouts
from legged_manip.deploy.runtime import (
    DeployCfg,
    PolicyRuntime,
    PolicySpec,
    RobotObservation,
    default_pose_targets,
    load_backend,
)
from legged_manip.robot import DEFAULT_ROBOT, get_robot

ROBOT = get_robot(DEFAULT_ROBOT)
LAYOUTS = deploy_layouts(ROBOT)
POLICY_BLOCKS = LAYOUTS.policy.blocks
POLICY_LAYOUT = LAYOUTS.policy
ROBOT_OBS_LAYOUT = LAYOUTS.robot_obs

SHIPPED_ONNX = Path(__file__).resolve().parents[2] / "resources" / "policies" / "widow_go1" / "exported" / "policy.onnx"
SCALE = np.array((0.45,) * 12 + (2.1, 1.0, 1.0, 2.1, 1.7, 2.1), dtype=np.float32)


def metadata(history_length: int = 3) -> dict:
    """Export metadata as ``rsl_rl_ext.export`` writes it (with the ``"robot"`` entry of exports from now on)."""
    return {"joint_names": list(ROBOT.actuated_joints), "default_joint_pos": list(ROBOT.default_actuated_pos),
            "action_delta_range": SCALE.tolist(), "dt": 0.02, "observation_layout": [list(b) for b in POLICY_BLOCKS],
            "inputs": {"obs": [-1, 75], "history": [-1, history_length, 75]}, "robot": ROBOT.name}


class RecordingBackend:
    """A fake policy: records its inputs and returns a fixed action sequence."""

    kind = "fake"

    def __init__(self, outputs: list[np.ndarray]) -> None:
        """Answer call k with ``outputs[k]``."""
        self.outputs = outputs
        self.calls: list[tuple[np.ndarray, np.ndarray]] = []

    def __call__(self, obs: np.ndarray, history: np.ndarray) -> np.ndarray:
        """Record the inputs, return the next output as a batch of one."""
        self.calls.append((obs.copy(), history.copy()))
        return self.outputs[len(self.calls) - 1][None, :]


def observation(value: float) -> RobotObservation:
    """A robot observation whose entries are all ``value`` (contacts 1)."""
    obs = RobotObservation.from_array(np.full(ROBOT_OBS_LAYOUT.dim, value, np.float32), ROBOT)
    obs.foot_contacts = np.ones(4, np.float32)
    return obs


def test_policy_state_applies_offsets_scales_and_the_waist_wrap() -> None:
    """s_t: joint offsets from the default pose (fingers at +-opening), velocity scale 0.05, waist wrapped."""
    runtime = PolicyRuntime(RecordingBackend([]), PolicySpec.from_metadata(metadata()), DeployCfg(finger_opening=0.03))
    obs = observation(0.0)
    obs.joint_pos = np.asarray(runtime.default_joint_pos, np.float32).copy()
    obs.joint_pos[ROBOT.all_joints.index("widow_waist")] = 3.5  # 3.5 - 2 pi = -2.783 after the wrap
    obs.joint_pos[ROBOT.all_joints.index("widow_left_finger")] = 0.01  # offset 0.01 - 0.03
    obs.joint_vel = np.full(20, 2.0, np.float32)
    obs.base_ang_vel = np.array([1.0, -2.0, 3.0], np.float32)
    obs.ee_goal_sphere = np.array([0.5, 0.1, -0.2], np.float32)
    runtime.last_action[:] = 0.25
    state = runtime.policy_state(obs)
    block = {name: state[POLICY_LAYOUT.slice(name)] for name in POLICY_LAYOUT.names}
    offsets = block["joint_pos"]
    assert offsets[ROBOT.all_joints.index("widow_waist")] == pytest.approx(3.5 - 2 * math.pi, abs=1e-6)
    assert offsets[ROBOT.all_joints.index("widow_left_finger")] == pytest.approx(-0.02, abs=1e-7)
    assert np.count_nonzero(offsets) == 2
    np.testing.assert_allclose(block["joint_vel"], 0.1, atol=1e-7)  # 2.0 x 0.05
    np.testing.assert_array_equal(block["base_ang_vel"], [1.0, -2.0, 3.0])
    np.testing.assert_array_equal(block["last_actions"], 0.25)
    np.testing.assert_array_equal(block["ee_goal_sphere"], np.float32([0.5, 0.1, -0.2]))
    np.testing.assert_array_equal(block["ee_goal_orn_delta"], 0.0)
    obs.base_ang_vel = np.array([np.nan, 500.0, -500.0], np.float32)
    np.testing.assert_array_equal(runtime.policy_state(obs)[POLICY_LAYOUT.slice("base_ang_vel")], [0, 100, -100])


def test_history_last_action_and_targets_follow_the_env() -> None:
    """History: zeros at the first step, frame 0 then frame 1 everywhere, then shifting; resets clear it."""
    outputs = [np.full(18, 0.1 * (k + 1), np.float32) for k in range(8)]
    backend = RecordingBackend(outputs)
    runtime = PolicyRuntime(backend, PolicySpec.from_metadata(metadata(history_length=3)))
    targets = [runtime.step(observation(float(k)), episode_start=(k == 0)) for k in range(5)]
    # Targets: default pose + action x delta range
    np.testing.assert_allclose(targets[1], np.asarray(ROBOT.default_actuated_pos) + 0.2 * SCALE, rtol=1e-6)
    states = [obs[0] for obs, _ in backend.calls]
    histories = [h[0] for _, h in backend.calls]
    frame = POLICY_LAYOUT.slice("base_roll_pitch")
    # The frame of step k carries roll = k, so a history reads as its list of rolls, oldest first
    assert [h[:, frame.start].tolist() for h in histories] == [[0, 0, 0], [0, 0, 0], [1, 1, 1], [1, 1, 2],
                                                               [1, 2, 3]]
    # The last action is the previous output (zero at the episode start)
    last = POLICY_LAYOUT.slice("last_actions")
    assert [float(s[last][0]) for s in states] == pytest.approx([0.0, 0.1, 0.2, 0.3, 0.4])

    runtime.step(observation(9.0), held_default=True)  # the robot held the default pose: last action 0
    assert float(backend.calls[-1][0][0, last][0]) == 0.0
    assert backend.calls[-1][1][0, :, frame.start].tolist() == [2, 3, 4]
    runtime.step(observation(7.0), episode_start=True)
    assert not backend.calls[-1][1].any() and float(backend.calls[-1][0][0, last][0]) == 0.0


def test_actions_are_clipped_before_they_become_targets() -> None:
    """Actions beyond DeployCfg.action_clip are clipped, non-finite ones zeroed."""
    wild = np.full(18, 5.0, np.float32)
    wild[0] = np.nan
    runtime = PolicyRuntime(RecordingBackend([wild]), PolicySpec.from_metadata(metadata()), DeployCfg(action_clip=2.0))
    targets = runtime.step(observation(0.0), episode_start=True)
    assert targets[0] == pytest.approx(ROBOT.default_actuated_pos[0])
    np.testing.assert_allclose(targets[1:], np.asarray(ROBOT.default_actuated_pos[1:]) + 2.0 * SCALE[1:], rtol=1e-6)


def test_bad_inputs_name_the_field() -> None:
    """Configs, observations and metadata that do not fit are refused with the field and its allowed range."""
    spec = PolicySpec.from_metadata(metadata())
    with pytest.raises(ValueError, match=r"DeployCfg.finger_opening: 0.1 is outside \[0.015, 0.037\] m"):
        PolicyRuntime(RecordingBackend([]), spec, DeployCfg(finger_opening=0.1))
    with pytest.raises(ValueError, match=r"DeployCfg.finger_opening: 0.01 is outside \[0.015, 0.037\] m"):
        DeployCfg(finger_opening=0.01).finger_opening_for(ROBOT)
    with pytest.raises(ValueError, match=r"DeployCfg\.finger_opening: nan must be a finite number"):
        DeployCfg(finger_opening=float("nan"))
    with pytest.raises(ValueError, match=r"DeployCfg\.action_clip"):
        DeployCfg(action_clip=0.0)
    with pytest.raises(ValueError, match=r"DeployCfg.num_threads: 0 is outside \[1, 64\]"):
        DeployCfg(num_threads=0)
    with pytest.raises(ValueError, match=r"RobotObservation\.joint_pos: 18 values, expected 20"):
        RobotObservation(**{**{n: np.zeros(w) for n, w in ROBOT_OBS_LAYOUT.blocks}, "joint_pos": np.zeros(18)},
                         robot=ROBOT)
    with pytest.raises(ValueError, match=r"robot observation: 53 values, expected 54"):
        RobotObservation.from_array(np.zeros(53), ROBOT)
    meta = metadata()
    meta["observation_layout"] = meta["observation_layout"][::-1]
    with pytest.raises(ValueError, match=r"'observation_layout'.*differs from the deploy layout"):
        PolicySpec.from_metadata(meta)
    meta = metadata()
    meta["observation_layout"] = [*meta["observation_layout"], ["ee_error", 3]]
    with pytest.raises(ValueError, match=r"also reads 'ee_error' \(trained with --env.policy-ee-error\)"):
        PolicySpec.from_metadata(meta)
    meta["observation_layout"] = [*meta["observation_layout"], ["height_scan", 35]]
    with pytest.raises(ValueError, match=r"'ee_error', 'height_scan' \(trained with --env.policy-ee-error and "
                                         r"--env.policy-height-scan\)"):
        PolicySpec.from_metadata(meta)
    with pytest.raises(ValueError, match="'joint_names'"):
        PolicySpec.from_metadata({**metadata(), "joint_names": ["a"] * 18})
    with pytest.raises(ValueError, match="no 'dt' entry"):
        PolicySpec.from_metadata({k: v for k, v in metadata().items() if k != "dt"})
    with pytest.raises(ValueError, match=r"policy metadata 'robot': no robot 'dog'; registered robots are"):
        PolicySpec.from_metadata({**metadata(), "robot": "dog"})
    with pytest.raises(ValueError, match=r"policy metadata 'robot': the policy is for robot 'dog', not 'widow_go1'"):
        PolicySpec.from_metadata({**metadata(), "robot": "dog"}, ROBOT)
    with pytest.raises(ValueError, match="must end in one of"):
        load_backend("policy.txt")
    with pytest.raises(FileNotFoundError, match="does not exist"):
        load_backend("missing.onnx")


def test_the_spec_keeps_the_robot_the_metadata_names_and_older_exports_default() -> None:
    """``"robot"`` in the metadata is resolved with ``get_robot``; without it the export is of ``DEFAULT_ROBOT``."""
    spec = PolicySpec.from_metadata(metadata())
    assert spec.robot is ROBOT and spec.extra["robot"] == "widow_go1"
    older = PolicySpec.from_metadata({k: v for k, v in metadata().items() if k != "robot"})
    assert older.robot is get_robot(DEFAULT_ROBOT)
    runtime = PolicyRuntime(RecordingBackend([]), spec)
    assert runtime.robot is ROBOT and runtime.layouts is LAYOUTS
    assert runtime.finger_opening == ROBOT.finger_open == DeployCfg().finger_opening_for(ROBOT)
    np.testing.assert_array_equal(runtime.default_joint_pos, np.float32([*ROBOT.default_actuated_pos,
                                                                         ROBOT.finger_open, -ROBOT.finger_open]))
    np.testing.assert_array_equal(default_pose_targets(ROBOT), np.float32(ROBOT.default_actuated_pos))
    assert runtime.last_action.shape == (18,) and runtime.history.shape == (1, 3, 75)


def test_shipped_onnx_loads_and_answers() -> None:
    """The shipped export's metadata passes the checks; one step gives finite targets near the default pose."""
    runtime = PolicyRuntime.from_file(SHIPPED_ONNX)
    assert runtime.backend.kind == "onnx" and runtime.spec.history_length == 10 and runtime.spec.dt == 0.02
    assert runtime.robot is get_robot(runtime.spec.extra.get("robot", DEFAULT_ROBOT))
    obs = observation(0.0)
    obs.joint_pos = runtime.default_joint_pos.copy()
    targets = runtime.step(obs, episode_start=True)
    assert targets.shape == (18,) and np.isfinite(targets).all()
    # |action| <= 1 (tanh heads), so each target lies within one delta range of the default
    assert np.all(np.abs(targets - runtime.spec.default_joint_pos) <= runtime.spec.action_delta_range + 1e-6)
    assert runtime.episode_step == 1 and runtime.history.any()


@pytest.mark.filterwarnings("ignore::DeprecationWarning")
def test_onnx_and_torchscript_runtimes_agree_with_pytorch(tmp_path: Path) -> None:
    """Both backends, fed the same observations, give the PyTorch policy's targets (within 1e-5)."""
    import torch

    from rsl_rl_ext.export import PolicyMetadata, export_onnx, export_torchscript
    from rsl_rl_ext.runner import ROAOnPolicyRunner
    from tests.rl.helpers import make_runner, small_agent_cfg

    runner = make_runner(small_agent_cfg(), runner_class=ROAOnPolicyRunner)
    actor = runner.alg.get_policy()
    meta = PolicyMetadata(joint_names=ROBOT.actuated_joints, default_joint_pos=ROBOT.default_actuated_pos,
                          action_delta_range=tuple(SCALE.tolist()), dt=0.02, observation_layout=POLICY_BLOCKS,
                          extra={"history_length": 10, "robot": ROBOT.name})
    runtimes = [PolicyRuntime.from_file(export_onnx(actor, tmp_path / "p.onnx", meta)),
                PolicyRuntime.from_file(export_torchscript(actor, tmp_path / "p.pt", meta))]
    assert [r.backend.kind for r in runtimes] == ["onnx", "torchscript"]
    assert all(r.robot is ROBOT for r in runtimes)
    wrapper = actor.as_onnx().eval()
    rng = np.random.default_rng(0)
    for k in range(4):
        obs = RobotObservation.from_array(rng.normal(0.0, 0.3, ROBOT_OBS_LAYOUT.dim).astype(np.float32), ROBOT)
        state, history = runtimes[0].policy_state(obs), runtimes[0].history.copy()
        with torch.no_grad():
            action = wrapper(torch.from_numpy(state[None]), torch.from_numpy(history)).numpy()[0]
        expected = runtimes[0].spec.default_joint_pos + action * SCALE
        for runtime in runtimes:
            np.testing.assert_allclose(runtime.step(obs, episode_start=(k == 0)), expected, atol=1e-5, rtol=0)
