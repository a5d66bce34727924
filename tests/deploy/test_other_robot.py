"""Nothing in the deploy package is hard-wired to the Go1 + WidowX's 18 / 20 joints: a robot description with another
arm gives layouts, messages, a runtime and a bridge of its own widths (no simulator, no policy file)."""

from __future__ import annotations

import dataclasses
import math
import socket
import threading

import numpy as np
import pytest

from legged_manip.deploy.bridge import ActionFilter, BridgeCfg, PolicyServer, RobotBridge
from legged_manip.deploy.layout import action_blocks, deploy_layouts, robot_obs_blocks
from legged_manip.deploy.policy_node import zero_controller
from legged_manip.deploy.protocol import CRC, HEADER, Codec, DecodeError, Flag, Message, MsgType, payload_widths
from legged_manip.deploy.runtime import DeployCfg, PolicyRuntime, PolicySpec, RobotObservation, default_pose_targets
from legged_manip.obs_layout import policy_blocks
from legged_manip.robot import RobotDescription, widow_go1


def with_arm(arm_joints: tuple[str, ...], name: str) -> RobotDescription:
    """The Go1 + WidowX with ``arm_joints`` (names of its arm, or new ones): defaults, efforts, the wrapped joint and
    the mirror's sign flips replaced consistently, finger range narrowed so that a Go1 value is out of it."""
    go1 = widow_go1()
    efforts = {j: v for j, v in go1.effort_limits.items() if j not in go1.arm_joints}
    efforts.update({j: go1.effort_limits.get(j, 3.0) for j in arm_joints})
    return dataclasses.replace(go1, name=name, arm_joints=arm_joints,
                               default_arm_pos=tuple(0.1 * k for k in range(len(arm_joints))),
                               effort_limits=efforts, wrapped_joint=arm_joints[1], finger_open=0.03,
                               finger_closed=0.01,
                               mirror_negated_arm_joints=tuple(j for j in go1.mirror_negated_arm_joints
                                                               if j in arm_joints))


FIVE = with_arm(("widow_shoulder", "widow_waist", "widow_elbow", "widow_wrist_angle", "widow_wrist_rotate"),
                "five_dof")
"""17 actuated joints, 19 in all; the wrapped joint (the waist) second in the arm."""
SEVEN = with_arm(("widow_waist", "widow_shoulder", "widow_elbow", "widow_forearm_roll", "widow_wrist_angle",
                  "widow_wrist_rotate", "extra_roll"), "seven_dof")
"""19 actuated joints, 21 in all."""


@pytest.mark.parametrize(("robot", "actuated", "policy_dim", "obs_dim"), [(FIVE, 17, 72, 52), (SEVEN, 19, 78, 56)])
def test_layouts_follow_the_robot(robot: RobotDescription, actuated: int, policy_dim: int, obs_dim: int) -> None:
    """s_t, the observation payload and the action payload have the robot's widths, block names unchanged."""
    joints = actuated + 2
    layouts = deploy_layouts(robot)
    assert robot.num_actuated == actuated and layouts.robot is robot and deploy_layouts(robot) is layouts
    assert layouts.policy.blocks == policy_blocks(robot)
    assert layouts.robot_obs.blocks == robot_obs_blocks(robot) and layouts.action.blocks == action_blocks(robot)
    assert layouts.policy.dim == policy_dim == 75 - 2 * 20 - 18 + 2 * joints + actuated
    assert layouts.robot_obs.dim == obs_dim == 54 - 2 * 20 + 2 * joints
    assert layouts.action.dim == actuated
    assert layouts.robot_obs.width("joint_pos") == layouts.policy.width("joint_pos") == joints
    assert layouts.policy.width("last_actions") == actuated
    go1 = deploy_layouts(widow_go1())
    assert layouts.policy.names == go1.policy.names and layouts.robot_obs.names == go1.robot_obs.names
    assert dict(payload_widths(robot)) == {MsgType.OBSERVATION: layouts.robot_obs.dim,
                                           MsgType.ACTION: actuated, MsgType.SHUTDOWN: 0}
    with pytest.raises(TypeError, match="expected a RobotDescription, got str"):
        deploy_layouts(robot.name)  # type: ignore[arg-type]


@pytest.mark.parametrize("robot", [FIVE, SEVEN])
def test_protocol_round_trips_the_robots_messages_and_refuses_the_go1s(robot: RobotDescription) -> None:
    """Observations, actions and shutdowns of the robot round-trip bit for bit; Go1-sized payloads are refused."""
    codec, go1 = Codec(robot), Codec(widow_go1())
    layouts = deploy_layouts(robot)
    rng = np.random.default_rng(0)
    for kind, width in ((MsgType.OBSERVATION, layouts.robot_obs.dim), (MsgType.ACTION, layouts.action.dim),
                        (MsgType.SHUTDOWN, 0)):
        payload = rng.normal(0.0, 1.0, width).astype(np.float32)
        data = codec.encode(Message(kind, 5, 4 if kind == MsgType.ACTION else 0, 99, payload, Flag.EPISODE_START))
        assert len(data) == HEADER.size + 4 * width + CRC.size == codec.message_bytes(kind)
        out = codec.decode(data)
        assert (out.msg_type, out.seq, out.flags) == (kind, 5, Flag.EPISODE_START)
        np.testing.assert_array_equal(out.payload, payload)
        if width:  # the Go1's codec refuses it, and the robot's refuses the Go1's
            with pytest.raises(DecodeError) as info:
                go1.decode(data)
            assert info.value.reason == "bad_payload"
            with pytest.raises(ValueError, match=rf"Message\.payload: {width} values, a {kind.name} carries"):
                go1.encode(Message(kind, 1, 0, 0, payload))
    go1_action = go1.encode(Message(MsgType.ACTION, 1, 1, 0, np.zeros(18, np.float32)))
    f = ActionFilter(robot)
    assert f.accept(go1_action, awaited=1) is None and f.stats.rejected["bad_payload"] == 1
    assert f.accept(codec.encode(Message(MsgType.ACTION, 2, 1, 0, np.ones(robot.num_actuated, np.float32))),
                    awaited=1) is not None


def test_runtime_follows_the_robot() -> None:
    """The runtime of a five-joint-arm export: its sizes, default pose, finger range and wrapped joint."""
    robot = FIVE
    layouts = deploy_layouts(robot)
    scale = np.full(robot.num_actuated, 0.5, np.float32)
    meta = {"joint_names": list(robot.actuated_joints), "default_joint_pos": list(robot.default_actuated_pos),
            "action_delta_range": scale.tolist(), "dt": 0.02,
            "observation_layout": [list(b) for b in layouts.policy.blocks],
            "inputs": {"obs": [-1, layouts.policy.dim], "history": [-1, 2, layouts.policy.dim]},
            "robot": robot.name}
    with pytest.raises(ValueError, match="'joint_names'"):  # not the Go1's order: checked against the robot
        PolicySpec.from_metadata({**meta, "robot": "widow_go1"})
    with pytest.raises(ValueError, match="no robot 'five_dof'"):  # not registered: pass the description
        PolicySpec.from_metadata(meta)
    spec = PolicySpec.from_metadata(meta, robot)
    assert spec.robot is robot
    with pytest.raises(ValueError, match=r"DeployCfg.finger_opening: 0.035 is outside \[0.01, 0.03\] m"):
        PolicyRuntime(lambda o, h: np.zeros((1, 17), np.float32), spec, DeployCfg(finger_opening=0.035))

    outputs = [np.full((1, robot.num_actuated), 0.2 * (k + 1), np.float32) for k in range(3)]
    calls: list[tuple[np.ndarray, np.ndarray]] = []

    def backend(obs: np.ndarray, history: np.ndarray) -> np.ndarray:
        calls.append((obs, history))
        return outputs[len(calls) - 1]

    runtime = PolicyRuntime(backend, spec)
    assert runtime.finger_opening == 0.03 and runtime.default_joint_pos.shape == (19,)
    assert runtime.history.shape == (1, 2, layouts.policy.dim) and runtime.last_action.shape == (17,)
    obs = RobotObservation.from_array(np.zeros(layouts.robot_obs.dim, np.float32), robot)
    obs.joint_pos = runtime.default_joint_pos.copy()
    obs.joint_pos[robot.wrapped_index] += 3.5  # the waist (arm joint 2) is wrapped, whatever its index
    state = runtime.policy_state(obs)
    offsets = state[layouts.policy.slice("joint_pos")]
    assert robot.wrapped_index == 13 and offsets[13] == pytest.approx(3.5 - 2 * math.pi, abs=1e-5)
    assert np.count_nonzero(offsets) == 1
    targets = [runtime.step(obs, episode_start=(k == 0)) for k in range(3)]
    np.testing.assert_allclose(targets[1], np.asarray(robot.default_actuated_pos) + 0.4 * scale, rtol=1e-6)
    assert calls[1][0][0, layouts.policy.slice("last_actions")].tolist() == pytest.approx([0.2] * 17)
    with pytest.raises(ValueError, match="robot observation of robot 'widow_go1'"):
        runtime.policy_state(RobotObservation.from_array(np.zeros(54, np.float32), widow_go1()))
    with pytest.raises(ValueError, match=r"RobotObservation\.joint_pos: 20 values, expected 19"):
        RobotObservation(**{**{n: np.zeros(w) for n, w in layouts.robot_obs.blocks}, "joint_pos": np.zeros(20)},
                         robot=robot)


def test_bridge_exchanges_the_robots_messages_over_loopback() -> None:
    """A robot side and a policy side (the zero controller) of a seven-joint arm exchange every step in time."""
    robot = SEVEN
    server_sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    server_sock.bind(("127.0.0.1", 0))
    server = PolicyServer(zero_controller(robot), robot, server_sock)
    thread = threading.Thread(target=server.serve, kwargs={"idle_timeout_s": 10.0}, daemon=True)
    thread.start()
    bridge = RobotBridge(BridgeCfg(policy_port=server_sock.getsockname()[1], robot_port=0, action_deadline_s=2.0,
                                   drain_s=0.0), robot)
    layout = deploy_layouts(robot).robot_obs
    rng = np.random.default_rng(0)
    try:
        steps = [bridge.exchange(RobotObservation.from_array(rng.normal(0.0, 0.1, layout.dim), robot),
                                 episode_start=(k == 0)) for k in range(5)]
    finally:
        bridge.close()
        thread.join(timeout=10.0)
        server_sock.close()
    assert not thread.is_alive() and server.shutdown
    assert [s.from_policy for s in steps] == [True] * 5
    for s in steps:
        assert s.targets.shape == (19,)
        np.testing.assert_array_equal(s.targets, default_pose_targets(robot))
    np.testing.assert_array_equal(bridge.safe_targets, np.float32(robot.default_actuated_pos))
    assert server.stats.accepted == 6 and server.stats.total_rejected == 0  # 5 observations and the shutdown
