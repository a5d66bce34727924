"""Observation layouts, the policy-state builder and the history buffer."""

from __future__ import annotations

import math

import pytest
import torch

from legged_manip.envs.observations import (
    HEIGHT_SCAN_DIM,
    JOINT_VEL_SCALE,
    HistoryBuffer,
    Layout,
    compute_policy_obs,
    height_scan,
    height_scan_points,
    obs_layouts,
)
from legged_manip.robot import widow_go1

ROBOT = widow_go1()
"""The robot of the default task."""
LAYOUTS = obs_layouts(ROBOT)
POLICY_LAYOUT, PRIVILEGED_LAYOUT = LAYOUTS.policy, LAYOUTS.privileged
WAIST_INDEX = LAYOUTS.wrapped_index



def test_policy_layout_slices() -> None:
    """s_t is 75 wide with every block in the paper's order."""
    assert POLICY_LAYOUT.dim == 75
    expected = {
        "base_roll_pitch": (0, 2),
        "base_ang_vel": (2, 5),
        "joint_pos": (5, 25),
        "joint_vel": (25, 45),
        "last_actions": (45, 63),
        "foot_contacts": (63, 67),
        "vel_commands": (67, 69),
        "ee_goal_sphere": (69, 72),
        "ee_goal_orn_delta": (72, 75),
    }
    assert POLICY_LAYOUT.names == tuple(expected)
    for name, (start, stop) in expected.items():
        assert POLICY_LAYOUT.slice(name) == slice(start, stop), name


def test_privileged_layout_slices() -> None:
    """e_t is 24 wide: mass, CoM, payload, friction, motor strength."""
    assert PRIVILEGED_LAYOUT.dim == 24
    expected = {"added_mass": (0, 1), "com_offset": (1, 4), "payload": (4, 5), "friction": (5, 6),
                "motor_strength": (6, 24)}
    assert PRIVILEGED_LAYOUT.names == tuple(expected)
    for name, (start, stop) in expected.items():
        assert PRIVILEGED_LAYOUT.slice(name) == slice(start, stop), name


def test_assemble_places_blocks_and_checks_widths() -> None:
    """Each block lands in its slice; a wrong width, a missing or an unknown block raises naming it."""
    n = 3
    parts = {name: torch.full((n, width), float(i)) for i, (name, width) in enumerate(PRIVILEGED_LAYOUT.blocks)}
    obs = PRIVILEGED_LAYOUT.assemble(parts)
    assert obs.shape == (n, 24)
    for i, name in enumerate(PRIVILEGED_LAYOUT.names):
        assert (obs[:, PRIVILEGED_LAYOUT.slice(name)] == float(i)).all()
    split = PRIVILEGED_LAYOUT.split(obs)
    torch.testing.assert_close(split["com_offset"], parts["com_offset"])

    bad = dict(parts, com_offset=torch.zeros(n, 2))
    with pytest.raises(ValueError, match="com_offset"):
        PRIVILEGED_LAYOUT.assemble(bad)
    missing = {k: v for k, v in parts.items() if k != "payload"}
    with pytest.raises(ValueError, match="payload"):
        PRIVILEGED_LAYOUT.assemble(missing)
    with pytest.raises(ValueError, match="gravity"):
        PRIVILEGED_LAYOUT.assemble(dict(parts, gravity=torch.zeros(n, 3)))
    with pytest.raises(ValueError, match="friction"):
        PRIVILEGED_LAYOUT.assemble(dict(parts, friction=torch.zeros(n + 1, 1)))
    with pytest.raises(KeyError, match="nope"):
        POLICY_LAYOUT.slice("nope")
    with pytest.raises(ValueError, match="twice"):
        Layout((("a", 1), ("a", 2)))


def test_compute_policy_obs_scales_and_wraps() -> None:
    """Joint velocities x 0.05, the waist offset wrapped, contacts as floats, the orientation delta zero."""
    n = 2
    joint_pos = torch.zeros(n, 20)
    joint_pos[:, WAIST_INDEX] = 1.5 * math.pi  # wraps to -pi/2
    joint_pos[:, 1] = 1.0  # FR thigh, default 0.8 -> offset 0.2
    default = torch.zeros(20)
    default[1] = 0.8
    obs = compute_policy_obs(
        LAYOUTS,
        roll=torch.tensor([0.1, -0.1]),
        pitch=torch.tensor([0.2, -0.2]),
        base_ang_vel_b=torch.ones(n, 3),
        joint_pos=joint_pos,
        default_joint_pos=default,
        joint_vel=torch.full((n, 20), 10.0),
        last_actions=torch.full((n, 18), 0.3),
        foot_contacts=torch.tensor([[True, False, True, False]] * n),
        vel_commands=torch.tensor([[0.5, 0.0]] * n),
        ee_goal_sphere=torch.tensor([[0.5, 0.1, 0.2]] * n),
    )
    parts = POLICY_LAYOUT.split(obs)
    torch.testing.assert_close(parts["base_roll_pitch"], torch.tensor([[0.1, 0.2], [-0.1, -0.2]]))
    torch.testing.assert_close(parts["joint_pos"][:, WAIST_INDEX], torch.full((n,), -0.5 * math.pi))
    torch.testing.assert_close(parts["joint_pos"][:, 1], torch.full((n,), 0.2))
    torch.testing.assert_close(parts["joint_vel"], torch.full((n, 20), 10.0 * JOINT_VEL_SCALE))
    torch.testing.assert_close(parts["foot_contacts"], torch.tensor([[1.0, 0.0, 1.0, 0.0]] * n))
    assert (parts["ee_goal_orn_delta"] == 0.0).all()


def frame(value: float, n: int = 2, dim: int = 75) -> torch.Tensor:
    """A frame filled with ``value``."""
    return torch.full((n, dim), value)


def test_history_get_returns_new_tensor() -> None:
    """get() never returns the buffer or a view of it."""
    hist = HistoryBuffer(num_envs=2, length=10, frame_dim=75, device="cpu")
    a, b = hist.get(), hist.get()
    assert a.shape == (2, 10, 75)
    assert a.data_ptr() != b.data_ptr()
    a.fill_(7.0)
    assert (hist.get() == 0.0).all()
    held = hist.get()
    hist.push(frame(1.0), torch.tensor([5, 5]))
    assert (held == 0.0).all()  # an earlier result does not change when the buffer does


def test_history_shifts_refills_and_resets() -> None:
    """push shifts by one frame (oldest first), refills at episode start, and reset zeroes masked envs."""
    hist = HistoryBuffer(num_envs=2, length=3, frame_dim=4, device="cpu")
    # Episode start (length <= 1): every slot becomes the frame
    hist.push(frame(1.0, dim=4), torch.tensor([1, 1]))
    assert (hist.get() == 1.0).all()
    # Later steps shift: the oldest frame drops out, the newest is last
    hist.push(frame(2.0, dim=4), torch.tensor([2, 2]))
    hist.push(frame(3.0, dim=4), torch.tensor([3, 3]))
    torch.testing.assert_close(hist.get()[:, :, 0], torch.tensor([[1.0, 2.0, 3.0]] * 2))
    # Env 1 starts a new episode: refilled; env 0 shifts
    hist.push(frame(4.0, dim=4), torch.tensor([4, 0]))
    torch.testing.assert_close(hist.get()[:, :, 0], torch.tensor([[2.0, 3.0, 4.0], [4.0, 4.0, 4.0]]))
    # Reset zeroes only the masked env
    hist.reset(torch.tensor([True, False]))
    torch.testing.assert_close(hist.get()[:, :, 0], torch.tensor([[0.0, 0.0, 0.0], [4.0, 4.0, 4.0]]))
    with pytest.raises(ValueError, match="frame"):
        hist.push(torch.zeros(2, 5), torch.tensor([3, 3]))


def test_height_scan_by_hand() -> None:
    """A ground sloping up along world x (h = 0.1 x) and a base at (1, 2, 0.5) yawed 90 degrees: its scan point
    (x 0.3, y -0.15) of the yaw frame lies at world (1.15, 2.3), where the ground is 0.115 high; less the offset
    0.33 the scan reads 0.5 - 0.115 - 0.33 = 0.055. Points beyond 1 m are clipped."""
    points = height_scan_points()
    assert points.shape == (HEIGHT_SCAN_DIM, 2) == (35, 2)
    assert points[0].tolist() == pytest.approx([-0.45, -0.3]) and points[1].tolist() == pytest.approx([-0.45, -0.15])
    slope = lambda xy: 0.1 * xy[..., 0]  # noqa: E731
    root = torch.tensor([[1.0, 2.0, 0.5]])
    scan = height_scan(root, torch.tensor([math.pi / 2]), slope, points, offset=0.33)
    k = next(i for i, p in enumerate(points.tolist()) if p == pytest.approx([0.3, -0.15]))
    assert float(scan[0, k]) == pytest.approx(0.055, abs=1e-6)
    # Yaw 90 degrees: the points' x runs along world y, so the heights vary only with the lateral offset.
    assert float(scan[0].max() - scan[0].min()) == pytest.approx(0.1 * 0.6, abs=1e-6)
    high = height_scan(torch.tensor([[0.0, 0.0, 5.0]]), torch.zeros(1), slope, points)
    assert torch.all(high == 1.0)
