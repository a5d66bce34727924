"""Termination rules: pure functions of batched tensors returning (N,) bool masks.

The tilt rule is the paper's "counter-productive tilt": a roll or pitch beyond the limit terminates only when it
leans away from the side of the EE goal (supplementary section 3; the reference code's ``check_termination``).
"""

from __future__ import annotations

import torch

from legged_manip.envs.commands import SPHERE_P, SPHERE_Y
from legged_manip.envs.config import TerminationCfg


def tilt_terminated(roll: torch.Tensor, pitch: torch.Tensor, goal_sphere: torch.Tensor,
                    cfg: TerminationCfg) -> torch.Tensor:
    """Roll or pitch beyond its limit in the direction that does not help reach the EE goal.

    Positive roll lifts the left side, positive pitch lowers the nose. With the goal yaw y and pitch p:
    (roll > limit and y >= 0) or (roll < -limit and y <= 0) or (pitch > limit and p >= 0)
    or (pitch < -limit and p <= 0).

    Args:
        roll: Base roll (N,) [rad].
        pitch: Base pitch (N,) [rad].
        goal_sphere: Current EE goals (N, 3) as (l, p, y) in the goal frame.
        cfg: Termination settings (``roll_limit``, ``pitch_limit``).

    Returns:
        (N,) bool.
    """
    roll_bad, pitch_bad = tilt_components(roll, pitch, goal_sphere, cfg)
    return roll_bad | pitch_bad


def tilt_components(roll: torch.Tensor, pitch: torch.Tensor, goal_sphere: torch.Tensor,
                    cfg: TerminationCfg) -> tuple[torch.Tensor, torch.Tensor]:
    """The two halves of :func:`tilt_terminated`: ``(roll_bad, pitch_bad)``, each (N,) bool (for diagnostics)."""
    goal_pitch = goal_sphere[:, SPHERE_P]
    goal_yaw = goal_sphere[:, SPHERE_Y]
    roll_bad = ((roll > cfg.roll_limit) & (goal_yaw >= 0.0)) | ((roll < -cfg.roll_limit) & (goal_yaw <= 0.0))
    pitch_bad = ((pitch > cfg.pitch_limit) & (goal_pitch >= 0.0)) | ((pitch < -cfg.pitch_limit) & (goal_pitch <= 0.0))
    return roll_bad, pitch_bad


def ground_slope(foot_ground: torch.Tensor, feet_x: torch.Tensor, feet_y: torch.Tensor) -> tuple[torch.Tensor,
                                                                                                   torch.Tensor]:
    """Roll and pitch [rad] of the ground under the four feet, in the base's heading frame, signed like the base's.

    The ground is higher on the left for a positive roll and higher at the rear for a positive pitch (nose down),
    so a body standing level on it has the tilt returned here.

    Args:
        foot_ground: Ground height under each foot (N, 4) [m], legs FR, FL, RR, RL.
        feet_x: Foot x in the heading (yaw-only) frame of the base (N, 4) [m].
        feet_y: Foot y in the same frame (N, 4) [m].
    """
    fr, fl, rr, rl = foot_ground.unbind(-1)
    dx = 0.5 * (feet_x[:, 0] + feet_x[:, 1] - feet_x[:, 2] - feet_x[:, 3])
    dy = 0.5 * (feet_y[:, 1] + feet_y[:, 3] - feet_y[:, 0] - feet_y[:, 2])
    pitch = torch.atan2(0.5 * (rr + rl - fr - fl), dx.clamp(min=1e-3))
    roll = torch.atan2(0.5 * (fl + rl - fr - rr), dy.clamp(min=1e-3))
    return roll, pitch


def height_terminated(base_height: torch.Tensor, cfg: TerminationCfg) -> torch.Tensor:
    """Base lower than ``cfg.base_height`` above the terrain under it (N,) bool.

    Args:
        base_height: Base height above the terrain directly below the base (N,) [m].
        cfg: Termination settings.
    """
    return base_height < cfg.base_height


def time_out(episode_length: torch.Tensor, max_len: int) -> torch.Tensor:
    """Envs that have run ``max_len`` policy steps (N,) bool, so an episode lasts at most ``max_len`` steps.

    Args:
        episode_length: Policy steps since each env's reset, counted after this step (N,) int.
        max_len: Episode limit in policy steps (``EnvCfg.max_episode_length``).
    """
    return episode_length >= max_len


def nonfinite_mask(*tensors: torch.Tensor) -> torch.Tensor:
    """Envs with any NaN or infinite value in any of ``tensors`` (N,) bool.

    Args:
        tensors: Tensors whose first dimension is the env (N,) or (N, ...); at least one.
    """
    if not tensors:
        raise ValueError("nonfinite_mask needs at least one tensor")
    masks = [~torch.isfinite(t.reshape(t.shape[0], -1)).all(dim=-1) for t in tensors]
    result = masks[0]
    for m in masks[1:]:
        result = result | m
    return result
