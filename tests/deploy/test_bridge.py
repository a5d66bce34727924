"""The UDP bridge between two processes on loopback: safe stop, restarts, and faults counted as injected.

The robot side here is synthetic (random readings, no simulator); ``test_sim2sim.py`` drives the simulator.
"""

from __future__ import annotations

import socket
from pathlib import Path

import numpy as np
import pytest

from legged_manip.deploy.bridge import BridgeCfg, FaultySocket, RobotBridge, parse_faults
from legged_manip.deploy.layout import deploy_layouts
from legged_manip.deploy.policy_node import spawn_policy_process, stop_policy_process
from legged_manip.deploy.protocol import HEADER
from legged_manip.deploy.runtime import RobotObservation, default_pose_targets
from legged_manip.robot import DEFAULT_ROBOT, get_robot

ROBOT = get_robot(DEFAULT_ROBOT)
"""The shipped policy's robot (its export names none, so it is the default one)."""
ROBOT_OBS_LAYOUT = deploy_layouts(ROBOT).robot_obs

SHIPPED_ONNX = Path(__file__).resolve().parents[2] / "resources" / "policies" / "widow_go1" / "exported" / "policy.onnx"
DEADLINE_S = 0.3
"""Generous for loopback on a loaded machine, so that only injected faults miss it."""


class RecordingSocket:
    """Collects what a FaultySocket passes on."""

    def __init__(self) -> None:
        """Nothing sent yet."""
        self.out: list[bytes] = []

    def sendto(self, data: bytes, addr: object) -> int:
        """Keep ``data``."""
        self.out.append(data)
        return len(data)


def test_faulty_socket_applies_each_fault_to_its_datagram() -> None:
    """drop, corrupt, truncate, duplicate, delay (before the next) and reorder (after the next), in send order."""
    inner = RecordingSocket()
    sock = FaultySocket(inner, parse_faults("2:drop,4:corrupt,6:truncate,8:duplicate,10:delay,13:reorder"))
    datagrams = [bytes([k]) * 40 for k in range(1, 16)]
    for data in datagrams:
        sock.sendto(data, ("127.0.0.1", 9))
    tags = [d[-1] for d in inner.out]  # the last byte survives every fault but truncation
    assert tags == [1, 3, 4, 5, 6, 7, 8, 8, 9, 10, 11, 12, 14, 13, 15]
    assert inner.out[2][HEADER.size] == 4 ^ 0xFF and len(inner.out[4]) == 20  # corrupted byte, half length
    assert sock.injected == {"drop": 1, "corrupt": 1, "truncate": 1, "duplicate": 1, "delay": 1, "reorder": 1}


def test_parse_faults_names_the_bad_entry() -> None:
    """Unknown kinds, bad numbers and adjacent faults are refused with the allowed values."""
    assert parse_faults(" 3:drop , 9:reorder") == {3: "drop", 9: "reorder"}
    with pytest.raises(ValueError, match=r"kind 'lose' is not one of \['drop'"):
        parse_faults("3:lose")
    with pytest.raises(ValueError, match=r"expected <datagram number >= 1>:<kind>"):
        parse_faults("0:drop")
    with pytest.raises(ValueError, match="at least 2 datagrams apart"):
        parse_faults("3:drop,4:corrupt")
    with pytest.raises(ValueError, match=r"BridgeCfg.action_deadline_s: 0.0 is outside \(0, 10\] s"):
        BridgeCfg(action_deadline_s=0.0)
    with pytest.raises(ValueError, match=r"BridgeCfg.policy_port: 70000 is outside \[0, 65535\]"):
        BridgeCfg(policy_port=70000)


def synthetic_observations(n: int, seed: int = 0) -> list[RobotObservation]:
    """Random readings around the default pose."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        obs = RobotObservation.from_array(rng.normal(0.0, 0.2, ROBOT_OBS_LAYOUT.dim).astype(np.float32), ROBOT)
        obs.joint_pos[:ROBOT.num_actuated] += np.asarray(default_pose_targets(ROBOT))
        out.append(obs)
    return out


def robot_bridge(port: int, obs_faults: str = "") -> RobotBridge:
    """A robot side on a free port, with faults on its observations."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    wrapped = FaultySocket(sock, parse_faults(obs_faults)) if obs_faults else sock
    return RobotBridge(BridgeCfg(policy_port=port, robot_port=0, action_deadline_s=DEADLINE_S, drain_s=0.3),
                       ROBOT, sock=wrapped)


def test_faults_on_both_directions_are_counted_and_never_applied(tmp_path: Path) -> None:
    """40 exchanges with 5 observation faults and 6 action faults: every counter is what the faults imply.

    Observations 4 (dropped), 16 (corrupted), 22 (truncated) and 28 (reordered behind 29) get no answer; 10 is
    duplicated. The policy answers the other 36, action k answering the k-th of them: action 6 (observation 7) is
    dropped, 12 (obs 13) delayed behind the next one, 17 (obs 19) reordered, 21 (obs 24) duplicated, 26 (obs 30)
    corrupted, 32 (obs 36) truncated. Every fault except the duplicates costs exactly one step of safe stop.
    """
    record = tmp_path / "sent.npz"
    proc, port = spawn_policy_process(SHIPPED_ONNX, record=record, idle_timeout_s=30.0,
                                      inject="6:drop,12:delay,17:reorder,21:duplicate,26:corrupt,32:truncate")
    bridge = robot_bridge(port, obs_faults="4:drop,10:duplicate,16:corrupt,22:truncate,28:reorder")
    steps = [bridge.exchange(obs, episode_start=(k == 0)) for k, obs in enumerate(synthetic_observations(40))]
    bridge.close()
    policy = stop_policy_process(proc)
    robot = bridge.summary()

    missed = [4, 7, 13, 16, 19, 22, 28, 30, 36]
    assert [s.obs_seq for s in steps if not s.from_policy] == missed
    assert robot["deadline_missed"] == 9 and robot["actions_applied"] == 31
    assert robot["safe_stop_events"] == [(seq - 1, 1) for seq in missed]
    assert robot["received"] == {"received": 36, "accepted": 31, "restarts": 0, "truncated": 1, "bad_magic": 0,
                                 "bad_version": 0, "bad_length": 0, "bad_crc": 1, "bad_type": 0, "bad_payload": 0,
                                 "bad_ref": 0, "duplicate": 1, "out_of_order": 1, "stale": 1}
    assert policy["actions_sent"] == 36
    assert policy["injected"] == {"drop": 1, "corrupt": 1, "truncate": 1, "duplicate": 1, "delay": 1, "reorder": 1}
    assert policy["received"] == {"received": 41, "accepted": 37, "restarts": 0, "truncated": 1, "bad_magic": 0,
                                  "bad_version": 0, "bad_length": 0, "bad_crc": 1, "bad_type": 0,
                                  "bad_payload": 0, "bad_ref": 0, "duplicate": 1, "out_of_order": 1, "stale": 0}

    # What the robot applied: exactly the policy's answer to that observation, or the default pose
    with np.load(record) as data:
        sent = dict(zip(data["obs_seq"].tolist(), data["targets"], strict=True))
    assert len(sent) == 36
    for step in steps:
        expected = sent[step.obs_seq] if step.from_policy else default_pose_targets(ROBOT)
        np.testing.assert_array_equal(step.targets, expected)
    assert len({tuple(t) for t in sent.values()}) == 36  # the answers differ, so a mix-up would show


def test_safe_stop_while_the_policy_is_gone_and_resume_after_its_restart() -> None:
    """Killing the policy process holds the default pose (one event); a new process on the port resumes it."""
    proc, port = spawn_policy_process(SHIPPED_ONNX, idle_timeout_s=30.0)
    bridge = robot_bridge(port)
    observations = synthetic_observations(12, seed=1)
    first = [bridge.exchange(obs, episode_start=(k == 0)) for k, obs in enumerate(observations[:5])]
    proc.kill()
    proc.wait()
    gone = [bridge.exchange(obs) for obs in observations[5:8]]  # nobody listens: refused sends, no answers
    proc, _ = spawn_policy_process(SHIPPED_ONNX, port=port, idle_timeout_s=30.0)
    back = [bridge.exchange(obs) for obs in observations[8:]]
    bridge.close()
    stop_policy_process(proc)
    assert [s.from_policy for s in first + gone + back] == [True] * 5 + [False] * 3 + [True] * 4
    for s in gone:
        np.testing.assert_array_equal(s.targets, default_pose_targets(ROBOT))
    summary = bridge.summary()
    assert summary["safe_stop_events"] == [(5, 3)] and summary["deadline_missed"] == 3
    assert summary["received"]["restarts"] == 1  # the new process counts its actions from 1 again

