"""Batched rotation, angle and coordinate helpers in torch, shared by the simulator, the task and the tools.

Conventions:
- quaternions are ``(x, y, z, w)`` (the Warp/Newton order), unit length, shape ``(..., 4)``;
- Euler angles are intrinsic roll-pitch-yaw about x, y, z (R = Rz(yaw) Ry(pitch) Rx(roll));
- spherical coordinates are ``(l, p, y)``: radius, pitch (elevation, positive up) and yaw (azimuth from +x
  towards +y), as the reference code's ``sphere2cart``/``cart2sphere``;
- the EE goal frame has its origin at (base_x, base_y, z0) in the world and is rotated by the base yaw only.

Every function works on any leading batch shape, never synchronises with the host and never branches on tensor
values, so it can run inside a CUDA graph.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import torch

_QX, _QY, _QZ, _QW = 0, 1, 2, 3
"""Component indices of an xyzw quaternion."""


def quat_rotate(quat: torch.Tensor, vec: torch.Tensor) -> torch.Tensor:
    """Rotate vectors by unit quaternions: v' = q v q*.

    Args:
        quat: Rotations (..., 4), xyzw.
        vec: Vectors (..., 3), broadcastable against ``quat``'s batch shape.

    Returns:
        The rotated vectors (..., 3).
    """
    q_vec, vec = torch.broadcast_tensors(quat[..., _QX : _QZ + 1], vec)
    q_w = quat[..., _QW : _QW + 1]
    # v' = v + w t + u x t with t = 2 (u x v), u the vector part
    t = 2.0 * torch.cross(q_vec, vec, dim=-1)
    return vec + q_w * t + torch.cross(q_vec, t, dim=-1)


def quat_rotate_inverse(quat: torch.Tensor, vec: torch.Tensor) -> torch.Tensor:
    """Rotate vectors by the inverse of unit quaternions: v' = q* v q (world to body for a body quaternion).

    Args:
        quat: Rotations (..., 4), xyzw.
        vec: Vectors (..., 3).

    Returns:
        The rotated vectors (..., 3).
    """
    return quat_rotate(quat_conjugate(quat), vec)


def quat_conjugate(quat: torch.Tensor) -> torch.Tensor:
    """Conjugate (the inverse of a unit quaternion), xyzw (..., 4)."""
    return torch.cat((-quat[..., _QX : _QZ + 1], quat[..., _QW : _QW + 1]), dim=-1)


def euler_xyz_from_quat(quat: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Roll, pitch and yaw of unit quaternions (the standard formulas; pitch by a clipped asin).

    Args:
        quat: Orientations (..., 4), xyzw.

    Returns:
        ``(roll, pitch, yaw)``, each (...,) [rad]: roll and yaw in (-pi, pi], pitch in [-pi/2, pi/2].
    """
    x, y, z, w = quat.unbind(dim=-1)
    roll = torch.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = torch.asin(torch.clamp(2.0 * (w * y - z * x), -1.0, 1.0))
    yaw = torch.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return roll, pitch, yaw


def quat_from_yaw(yaw: torch.Tensor) -> torch.Tensor:
    """Quaternions (..., 4), xyzw, of rotations by ``yaw`` (...,) [rad] about the world z axis."""
    half = 0.5 * yaw
    zeros = torch.zeros_like(yaw)
    return torch.stack((zeros, zeros, torch.sin(half), torch.cos(half)), dim=-1)


def yaw_quat(quat: torch.Tensor) -> torch.Tensor:
    """The yaw-only part of orientations: roll and pitch removed (..., 4), xyzw."""
    return quat_from_yaw(euler_xyz_from_quat(quat)[2])


def wrap_to_pi(angle: torch.Tensor) -> torch.Tensor:
    """Wrap angles [rad] to [-pi, pi): (angle + pi) mod 2 pi - pi (as the reference code)."""
    return torch.remainder(angle + math.pi, 2.0 * math.pi) - math.pi


def sphere_to_cart(sphere: torch.Tensor) -> torch.Tensor:
    """Spherical (l, p, y) to Cartesian: x = l cos p cos y, y = l cos p sin y, z = l sin p.

    Args:
        sphere: Points (..., 3) as (radius [m], pitch [rad], yaw [rad]).

    Returns:
        Points (..., 3) as (x, y, z) [m].
    """
    length, pitch, yaw = sphere.unbind(dim=-1)
    cos_p = torch.cos(pitch)
    return torch.stack((length * cos_p * torch.cos(yaw), length * cos_p * torch.sin(yaw), length * torch.sin(pitch)),
                       dim=-1)


def cart_to_sphere(cart: torch.Tensor) -> torch.Tensor:
    """Cartesian to spherical: l = |(x, y, z)|, p = atan2(z, |(x, y)|), y = atan2(y, x).

    Args:
        cart: Points (..., 3) [m].

    Returns:
        Points (..., 3) as (radius [m], pitch in [-pi/2, pi/2] [rad], yaw in (-pi, pi] [rad]).
    """
    x, y, z = cart.unbind(dim=-1)
    norm_xy = torch.sqrt(x * x + y * y)
    return torch.stack((torch.linalg.vector_norm(cart, dim=-1), torch.atan2(z, norm_xy), torch.atan2(y, x)), dim=-1)


def rotate_z(vec: torch.Tensor, angle: torch.Tensor) -> torch.Tensor:
    """Rotate vectors (..., 3) by ``angle`` (...,) [rad] about the z axis."""
    cos_a = torch.cos(angle)
    sin_a = torch.sin(angle)
    x, y, z = vec.unbind(dim=-1)
    return torch.stack((cos_a * x - sin_a * y, sin_a * x + cos_a * y, z), dim=-1)


def goal_frame_origin(base_pos: torch.Tensor, z0: float) -> torch.Tensor:
    """Origin (..., 3) of the EE goal frame: the base's x and y and a fixed world height ``z0`` [m]."""
    return torch.cat((base_pos[..., :2], torch.full_like(base_pos[..., 2:3], z0)), dim=-1)


def world_to_goal_frame(p_world: torch.Tensor, base_pos: torch.Tensor, base_yaw: torch.Tensor,
                        z0: float) -> torch.Tensor:
    """Express world points in the EE goal frame (origin (base_x, base_y, z0), rotated by the base yaw only).

    Args:
        p_world: Points (..., 3) in the world [m].
        base_pos: Base positions (..., 3) in the world [m].
        base_yaw: Base yaw angles (...,) [rad].
        z0: Height of the frame origin in the world [m] (0.53 in the paper).

    Returns:
        The points (..., 3) in the goal frame [m].
    """
    return rotate_z(p_world - goal_frame_origin(base_pos, z0), -base_yaw)


def goal_frame_to_world(p_goal: torch.Tensor, base_pos: torch.Tensor, base_yaw: torch.Tensor,
                        z0: float) -> torch.Tensor:
    """Inverse of :func:`world_to_goal_frame`: goal-frame points (..., 3) to world points (..., 3) [m]."""
    return rotate_z(p_goal, base_yaw) + goal_frame_origin(base_pos, z0)


def sample_uniform(low: float | Sequence[float], high: float | Sequence[float], shape: Sequence[int],
                   generator: torch.Generator | None, device: torch.device | str) -> torch.Tensor:
    """Draw ``shape`` values from U[low, high).

    Scalar bounds apply to every value; sequence bounds give one range per entry of the last dimension. Bounds are
    Python numbers, so no host-to-device copy happens (safe inside a CUDA graph).

    Args:
        low: Lower bound, or one per entry of the last dimension.
        high: Upper bound, or one per entry of the last dimension.
        shape: Output shape.
        generator: Source of randomness on ``device`` (None: torch's default generator).
        device: Output device.

    Returns:
        A float32 tensor of ``shape``.

    Raises:
        ValueError: when sequence bounds do not match the last dimension.
    """
    unit = torch.rand(tuple(shape), generator=generator, device=device)
    if not isinstance(low, Sequence) and not isinstance(high, Sequence):
        return low + (high - low) * unit
    lows = list(low) if isinstance(low, Sequence) else [low] * shape[-1]
    highs = list(high) if isinstance(high, Sequence) else [high] * shape[-1]
    if len(lows) != shape[-1] or len(highs) != shape[-1]:
        raise ValueError(f"sample_uniform: {len(lows)} and {len(highs)} bounds for a last dimension of {shape[-1]}")
    columns = [lo + (hi - lo) * unit[..., k] for k, (lo, hi) in enumerate(zip(lows, highs, strict=True))]
    return torch.stack(columns, dim=-1)


def world_to_goal_sphere(p_world: torch.Tensor, base_pos: torch.Tensor, base_yaw: torch.Tensor,
                         z0: float) -> torch.Tensor:
    """World points (..., 3) as spherical (l, p, y) coordinates (..., 3) of the EE goal frame (e.g. the EE)."""
    return cart_to_sphere(world_to_goal_frame(p_world, base_pos, base_yaw, z0))
