"""Observation layouts (the policy state s_t and the privileged extrinsics e_t) and the s_t history buffer.

Blocks are addressed by name through :class:`Layout`; no other module slices an observation by number.
Joint blocks are in the robot's policy order (:class:`~legged_manip.robot.RobotDescription`): legs, then the arm,
then the fingers; :func:`obs_layouts` builds the layouts of one robot.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import torch

from legged_manip.math_utils import wrap_to_pi
from legged_manip.obs_layout import (  # noqa: F401  (the scales are part of this module's interface)
    ACTOR_EXTRA_GROUPS,
    ACTOR_GROUP_FLAGS,
    ANG_VEL_SCALE,
    EE_ERROR_DIM,
    EE_ERROR_GROUP,
    HEIGHT_SCAN_GROUP,
    JOINT_VEL_SCALE,
    OBS_CLAMP,
    BlockLayout,
    policy_blocks,
    privileged_blocks,
)
from legged_manip.robot import RobotDescription


class Layout(BlockLayout):
    """Named, contiguous blocks of a flat observation vector, with the torch assembly and split."""

    def __init__(self, blocks: Sequence[tuple[str, int]]) -> None:
        """Build a layout from ``(name, width)`` pairs, in order (errors name "observation" blocks)."""
        super().__init__(blocks, what="observation")

    def assemble(self, parts: Mapping[str, torch.Tensor]) -> torch.Tensor:
        """Concatenate the blocks in layout order into an (N, dim) tensor.

        Args:
            parts: One (N, width) tensor per block (a width-1 block may also be (N,)).

        Raises:
            ValueError: naming the block that is missing, unknown, or of the wrong shape.
        """
        unknown = sorted(set(parts) - set(self._slices))
        if unknown:
            raise ValueError(f"unknown observation block(s) {unknown}; blocks are {list(self._slices)}")
        columns = []
        batch: int | None = None
        for name, width in self.blocks:
            if name not in parts:
                raise ValueError(f"observation block {name!r} is missing")
            value = parts[name]
            if value.dim() == 1 and width == 1:
                value = value.unsqueeze(-1)
            if value.dim() != 2 or value.shape[1] != width:
                raise ValueError(f"observation block {name!r}: expected shape (N, {width}), got {tuple(value.shape)}")
            if batch is None:
                batch = value.shape[0]
            elif value.shape[0] != batch:
                raise ValueError(f"observation block {name!r}: batch size {value.shape[0]}, others have {batch}")
            columns.append(value)
        return torch.cat(columns, dim=-1)

    def split(self, obs: torch.Tensor) -> dict[str, torch.Tensor]:
        """Views of every block of (..., dim) observations, by name."""
        return {name: obs[..., s] for name, s in self._slices.items()}


@dataclass(frozen=True)
class ObsLayouts:
    """The observation layouts of one robot."""

    policy: Layout
    """The policy state s_t (75 values for the Go1 + WidowX; :func:`legged_manip.obs_layout.policy_blocks`)."""
    privileged: Layout
    """The privileged extrinsics e_t (24 values; :func:`legged_manip.obs_layout.privileged_blocks`)."""
    wrapped_index: int
    """Index of the joint whose position offset is wrapped to [-pi, pi) in a full joint block (the waist)."""


def obs_layouts(robot: RobotDescription) -> ObsLayouts:
    """The layouts of s_t and e_t for ``robot``."""
    return ObsLayouts(policy=Layout(policy_blocks(robot)), privileged=Layout(privileged_blocks(robot)),
                      wrapped_index=robot.wrapped_index)


def joint_pos_offsets(joint_pos: torch.Tensor, default_joint_pos: torch.Tensor, wrapped_index: int) -> torch.Tensor:
    """q - q_default for all joints (N, 20), the offset of joint ``wrapped_index`` (the waist) wrapped to [-pi, pi)
    (reference code)."""
    offsets = joint_pos - default_joint_pos
    i = wrapped_index
    return torch.cat((offsets[..., :i], wrap_to_pi(offsets[..., i : i + 1]), offsets[..., i + 1 :]), dim=-1)


def compute_policy_obs(layouts: ObsLayouts, *, roll: torch.Tensor, pitch: torch.Tensor, base_ang_vel_b: torch.Tensor,
                       joint_pos: torch.Tensor, default_joint_pos: torch.Tensor, joint_vel: torch.Tensor,
                       last_actions: torch.Tensor, foot_contacts: torch.Tensor, vel_commands: torch.Tensor,
                       ee_goal_sphere: torch.Tensor) -> torch.Tensor:
    """Assemble s_t (N, 75) from raw quantities, applying the scales of :mod:`legged_manip.obs_layout`.

    Args:
        layouts: The robot's layouts (:func:`obs_layouts`).
        roll: Base roll (N,) [rad].
        pitch: Base pitch (N,) [rad].
        base_ang_vel_b: Base angular velocity in the base frame (N, 3) [rad/s].
        joint_pos: Joint positions (N, 20), policy order incl. fingers.
        default_joint_pos: Default joint positions (20,) or (N, 20).
        joint_vel: Joint velocities (N, 20).
        last_actions: The newest policy output (N, 18), before the delay.
        foot_contacts: Foot contact flags (N, 4), bool or float, FR, FL, RR, RL.
        vel_commands: Velocity commands (N, 2).
        ee_goal_sphere: Current EE goal (N, 3) as (l, p, y).

    Returns:
        (N, 75) observations.
    """
    return layouts.policy.assemble(
        {
            "base_roll_pitch": torch.stack((roll, pitch), dim=-1),
            "base_ang_vel": base_ang_vel_b * ANG_VEL_SCALE,
            "joint_pos": joint_pos_offsets(joint_pos, default_joint_pos, layouts.wrapped_index),
            "joint_vel": joint_vel * JOINT_VEL_SCALE,
            "last_actions": last_actions,
            "foot_contacts": foot_contacts.to(joint_pos.dtype),
            "vel_commands": vel_commands,
            "ee_goal_sphere": ee_goal_sphere,
            "ee_goal_orn_delta": torch.zeros_like(ee_goal_sphere),
        }
    )


HEIGHT_SCAN_X = (-0.45, -0.3, -0.15, 0.0, 0.15, 0.3, 0.45)
"""Forward offsets [m] of the critic's height-scan points from the base, in the base's yaw frame."""
HEIGHT_SCAN_Y = (-0.3, -0.15, 0.0, 0.15, 0.3)
"""Lateral offsets [m] of the height-scan points (symmetric: the mirror maps y to -y)."""
HEIGHT_SCAN_DIM = len(HEIGHT_SCAN_X) * len(HEIGHT_SCAN_Y)
"""Width of the height scan (points x-major: all y of the first x, then the next x)."""


ACTOR_GROUP_WIDTHS = {EE_ERROR_GROUP: EE_ERROR_DIM, HEIGHT_SCAN_GROUP: HEIGHT_SCAN_DIM}
"""Width of each group an actor may read besides s_t."""


def actor_extra_blocks(cfg: Any) -> tuple[tuple[str, int], ...]:
    """The groups the actor of an env config ``cfg`` reads after s_t as ``(name, width)``, in its order
    (:data:`ACTOR_EXTRA_GROUPS`), each whose flag (:data:`ACTOR_GROUP_FLAGS`, e.g. ``cfg.policy_ee_error``) is on."""
    return tuple((name, ACTOR_GROUP_WIDTHS[name]) for name in ACTOR_EXTRA_GROUPS
                 if getattr(cfg, ACTOR_GROUP_FLAGS[name]))


def height_scan_points() -> torch.Tensor:
    """(HEIGHT_SCAN_DIM, 2) offsets (x, y) [m] of the scan points in the base's yaw frame, x-major."""
    xs, ys = torch.tensor(HEIGHT_SCAN_X), torch.tensor(HEIGHT_SCAN_Y)
    return torch.stack(torch.meshgrid(xs, ys, indexing="ij"), dim=-1).reshape(-1, 2)


def height_scan_mirror() -> tuple[tuple[int, float], ...]:
    """The left-right mirror of the height scan as ``(source, sign)`` pairs: point (x, y) takes (x, -y)."""
    ny = len(HEIGHT_SCAN_Y)
    return tuple((ix * ny + (ny - 1 - iy), 1.0) for ix in range(len(HEIGHT_SCAN_X)) for iy in range(ny))


def height_scan(root_pos: torch.Tensor, yaw: torch.Tensor, terrain_height: Callable[[torch.Tensor], torch.Tensor],
                points: torch.Tensor, offset: float = 0.0) -> torch.Tensor:
    """The base's height [m] above the ground at each scan point less ``offset``, clipped to [-1, 1] (legged_gym's
    measured heights, unscaled and with the opposite sign: a bump ahead reads lower).

    Args:
        root_pos: (N, 3) base positions in the world [m].
        yaw: (N,) base yaw [rad]; the points turn with it (roll and pitch do not tilt them).
        terrain_height: Ground height under world xy (..., 2) -> (...), e.g. ``sim.terrain_height``.
        points: (P, 2) offsets in the base's yaw frame, e.g. :func:`height_scan_points`.
        offset: Subtracted from every height [m] (the nominal base height, so that flat ground reads about 0).

    Returns:
        (N, P) base z minus the ground height under each point, minus ``offset``.
    """
    c, s = torch.cos(yaw).unsqueeze(-1), torch.sin(yaw).unsqueeze(-1)  # (N, 1)
    px, py = points[:, 0].to(root_pos), points[:, 1].to(root_pos)
    world_xy = torch.stack((root_pos[:, :1] + c * px - s * py, root_pos[:, 1:2] + s * px + c * py), dim=-1)
    return (root_pos[:, 2:3] - terrain_height(world_xy) - offset).clamp(-1.0, 1.0)


class HistoryBuffer:
    """The previous ``length`` policy states of every env, oldest first (the adaptation module's input).

    Call :meth:`get` for the observation of this step, then :meth:`push` with the frame just assembled, so the
    history holds frames t-length ... t-1 and never the current one (reference code).
    """

    def __init__(self, num_envs: int, length: int, frame_dim: int, device: torch.device | str,
                 dtype: torch.dtype = torch.float32) -> None:
        """Allocate a zeroed (num_envs, length, frame_dim) buffer."""
        if length < 1 or frame_dim < 1 or num_envs < 1:
            raise ValueError(f"history buffer sizes must be positive, got {num_envs=}, {length=}, {frame_dim=}")
        self.length = length
        self.frame_dim = frame_dim
        self._buffer = torch.zeros(num_envs, length, frame_dim, device=device, dtype=dtype)

    def get(self) -> torch.Tensor:
        """A new (N, length, frame_dim) tensor of the history, oldest frame first (never a view of the buffer)."""
        return self._buffer.clone()

    def push(self, frame: torch.Tensor, episode_length: torch.Tensor) -> None:
        """Append ``frame`` (N, frame_dim), dropping the oldest frame.

        Envs with ``episode_length`` (N,) <= 1 (the first step of an episode) instead get every slot set to a copy
        of ``frame``.
        """
        if frame.shape != (self._buffer.shape[0], self.frame_dim):
            raise ValueError(f"history frame: expected shape {(self._buffer.shape[0], self.frame_dim)}, "
                             f"got {tuple(frame.shape)}")
        frame = frame.to(self._buffer.dtype).unsqueeze(1)  # (N, 1, D)
        shifted = torch.cat((self._buffer[:, 1:], frame), dim=1)
        refill = (episode_length <= 1).view(-1, 1, 1)
        self._buffer.copy_(torch.where(refill, frame.expand_as(self._buffer), shifted))

    def reset(self, mask: torch.Tensor) -> None:
        """Zero the history of the envs in ``mask`` (N,) bool."""
        self._buffer.masked_fill_(mask.view(-1, 1, 1), 0.0)
