"""Rotations, angles, spherical coordinates and the EE goal frame on known points."""

from __future__ import annotations

import math

import torch

from legged_manip import math_utils as mu


def quat_mul(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """Hamilton product of xyzw quaternions (test helper)."""
    ax, ay, az, aw = a.unbind(-1)
    bx, by, bz, bw = b.unbind(-1)
    return torch.stack(
        (
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz,
        ),
        dim=-1,
    )


def axis_quat(axis: int, angle: float) -> torch.Tensor:
    """xyzw quaternion of a rotation by ``angle`` about coordinate axis ``axis`` (test helper)."""
    q = torch.zeros(4)
    q[axis] = math.sin(angle / 2.0)
    q[3] = math.cos(angle / 2.0)
    return q


def quat_from_rpy(roll: float, pitch: float, yaw: float) -> torch.Tensor:
    """q = qz(yaw) qy(pitch) qx(roll), i.e. R = Rz Ry Rx (test helper)."""
    return quat_mul(axis_quat(2, yaw), quat_mul(axis_quat(1, pitch), axis_quat(0, roll)))


def test_quat_rotate_known_points() -> None:
    """90 degrees about z takes x to y; about x takes y to z; the inverse undoes it."""
    qz = axis_quat(2, math.pi / 2).expand(2, 4)
    vecs = torch.tensor([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    torch.testing.assert_close(mu.quat_rotate(qz, vecs), torch.tensor([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]]))
    qx = axis_quat(0, math.pi / 2)
    torch.testing.assert_close(mu.quat_rotate(qx, torch.tensor([0.0, 1.0, 0.0])), torch.tensor([0.0, 0.0, 1.0]))
    q = quat_from_rpy(0.3, -0.2, 1.0).expand(2, 4)
    torch.testing.assert_close(mu.quat_rotate_inverse(q, mu.quat_rotate(q, vecs)), vecs)


def test_euler_roundtrip_and_yaw_quat() -> None:
    """Euler angles come back from a composed quaternion; the yaw quaternion keeps only the yaw."""
    q = quat_from_rpy(0.3, -0.2, 1.0).unsqueeze(0)
    roll, pitch, yaw = mu.euler_xyz_from_quat(q)
    torch.testing.assert_close(torch.stack((roll, pitch, yaw), -1), torch.tensor([[0.3, -0.2, 1.0]]))
    torch.testing.assert_close(mu.yaw_quat(q), axis_quat(2, 1.0).unsqueeze(0))
    # Pitch beyond the asin domain through rounding is clipped: a pure 90-degree pitch stays finite
    _, pitch_90, _ = mu.euler_xyz_from_quat(axis_quat(1, math.pi / 2).unsqueeze(0) * 1.0000001)
    assert torch.isfinite(pitch_90).all()
    torch.testing.assert_close(pitch_90, torch.tensor([math.pi / 2]))


def test_wrap_to_pi() -> None:
    """(a + pi) mod 2 pi - pi: 3 pi/2 -> -pi/2, pi -> -pi, -pi -> -pi, 0.5 -> 0.5, -7 -> -7 + 2 pi."""
    angles = torch.tensor([1.5 * math.pi, math.pi, -math.pi, 0.5, -7.0])
    expected = torch.tensor([-0.5 * math.pi, -math.pi, -math.pi, 0.5, -7.0 + 2 * math.pi])
    torch.testing.assert_close(mu.wrap_to_pi(angles), expected)


def test_sphere_to_cart_known_points() -> None:
    """x = l cos p cos y, y = l cos p sin y, z = l sin p."""
    sphere = torch.tensor(
        [
            [1.0, 0.0, 0.0],  # straight ahead -> (1, 0, 0)
            [2.0, 0.0, math.pi / 2],  # yaw 90 degrees -> (0, 2, 0)
            [1.0, math.pi / 2, 0.0],  # pitch 90 degrees -> (0, 0, 1)
            [2.0, math.pi / 6, math.pi / 3],  # cos p = sqrt3/2: x = 2 sqrt3/2 1/2, y = 2 sqrt3/2 sqrt3/2, z = 1
        ]
    )
    cart = torch.tensor(
        [
            [1.0, 0.0, 0.0],
            [0.0, 2.0, 0.0],
            [0.0, 0.0, 1.0],
            [math.sqrt(3) / 2, 1.5, 1.0],
        ]
    )
    torch.testing.assert_close(mu.sphere_to_cart(sphere), cart)
    # Inverse on points away from the poles (the pole's yaw is arbitrary)
    torch.testing.assert_close(mu.cart_to_sphere(cart[[0, 1, 3]]), sphere[[0, 1, 3]])
    # cart_to_sphere: (0, -1, -1): l = sqrt2, p = atan2(-1, 1) = -pi/4, y = atan2(-1, 0) = -pi/2
    torch.testing.assert_close(mu.cart_to_sphere(torch.tensor([0.0, -1.0, -1.0])),
                               torch.tensor([math.sqrt(2), -math.pi / 4, -math.pi / 2]))


def test_sphere_cart_roundtrip_random() -> None:
    """cart_to_sphere inverts sphere_to_cart inside the goal sampling ranges."""
    g = torch.Generator().manual_seed(0)
    sphere = mu.sample_uniform((0.2, -1.2, -1.8), (0.7, 0.6, 1.8), (256, 3), g, "cpu")
    torch.testing.assert_close(mu.cart_to_sphere(mu.sphere_to_cart(sphere)), sphere, atol=1e-5, rtol=1e-5)


def test_goal_frame_known_points() -> None:
    """Origin (base_x, base_y, 0.53), rotated by the base yaw only; the base height does not matter."""
    base_pos = torch.tensor([[1.0, 2.0, 0.3], [1.0, 2.0, 0.45]])
    base_yaw = torch.tensor([math.pi / 2, math.pi / 2])
    p_world = torch.tensor(
        [
            [1.0, 3.0, 0.53],  # 1 m along world +y = the base's heading -> (1, 0, 0)
            [0.0, 2.0, 1.03],  # world -x is the base's left, 0.5 m above the frame -> (0, 1, 0.5)
        ]
    )
    expected = torch.tensor([[1.0, 0.0, 0.0], [0.0, 1.0, 0.5]])
    goal = mu.world_to_goal_frame(p_world, base_pos, base_yaw, 0.53)
    torch.testing.assert_close(goal, expected)
    torch.testing.assert_close(mu.goal_frame_to_world(goal, base_pos, base_yaw, 0.53), p_world)


def test_goal_frame_ignores_roll_and_pitch() -> None:
    """The yaw taken from a rolled and pitched base gives the same frame as the pure-yaw base."""
    q = quat_from_rpy(0.15, -0.1, 0.7).unsqueeze(0)
    _, _, yaw = mu.euler_xyz_from_quat(q)
    p = torch.tensor([[0.4, -0.2, 0.8]])
    base = torch.tensor([[0.1, 0.2, 0.33]])
    torch.testing.assert_close(mu.world_to_goal_frame(p, base, yaw, 0.53),
                               mu.world_to_goal_frame(p, base, torch.tensor([0.7]), 0.53))
    torch.testing.assert_close(mu.rotate_z(torch.tensor([[1.0, 0.0, 0.2]]), torch.tensor([0.7])),
                               mu.quat_rotate(mu.quat_from_yaw(torch.tensor([0.7])), torch.tensor([[1.0, 0.0, 0.2]])))
