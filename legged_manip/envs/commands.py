"""The two commands of the unified policy: a base velocity (v_x, yaw rate) and an end-effector position goal.

Both are batched over N envs and selected with boolean masks (N,), never with index lists: every per-step
function has static shapes, draws random numbers for all N envs (and keeps only the selected ones) and never
reads a tensor value on the host, so it can run inside a CUDA graph and is deterministic given a generator.
"""

from __future__ import annotations

import torch

from legged_manip import math_utils as mu
from legged_manip.envs.config import EEGoalCfg, VelocityCommandCfg
from legged_manip.math_utils import cart_to_sphere, sample_uniform, sphere_to_cart

VEL_CMD_DIM = 2
"""Width of the velocity command: (v_x [m/s], yaw rate [rad/s])."""
VEL_CMD_LIN_X = 0
"""Column of v_x in the velocity command."""
VEL_CMD_YAW = 1
"""Column of the yaw rate in the velocity command."""

SPHERE_L, SPHERE_P, SPHERE_Y = 0, 1, 2
"""Columns of a spherical point (l, p, y)."""
_AXIS_Z = 2
"""Column of z in a Cartesian point."""


# ---------------------------------------------------------------------------------------------------------------------
# Velocity command
# ---------------------------------------------------------------------------------------------------------------------


def apply_dead_band(commands: torch.Tensor, cfg: VelocityCommandCfg) -> torch.Tensor:
    """Zero whole commands unless v_x > ``dead_band_lin_vel_x`` or |yaw rate| > ``dead_band_ang_vel_yaw``.

    Args:
        commands: Velocity commands (N, 2).
        cfg: Velocity-command settings.

    Returns:
        A new (N, 2) tensor.
    """
    active = (commands[:, VEL_CMD_LIN_X] > cfg.dead_band_lin_vel_x) | (
        commands[:, VEL_CMD_YAW].abs() > cfg.dead_band_ang_vel_yaw
    )
    return commands * active.unsqueeze(-1).to(commands.dtype)


def sample_velocity_commands(cfg: VelocityCommandCfg, n: int, generator: torch.Generator | None,
                             device: torch.device | str) -> torch.Tensor:
    """Draw ``n`` velocity commands: v_x ~ U(lin_vel_x_range), yaw rate ~ U(ang_vel_yaw_range), then the dead band.

    With ``cfg.turn_in_place_share`` > 0, that share of the commands (chosen at random) turns on the spot instead:
    v_x ~ U(``turn_lin_vel_x_range``) (default 0), |yaw rate| ~ U(dead_band_ang_vel_yaw, max |yaw range|) with a
    random sign. The extra numbers are drawn only then, so the default draws the reference's stream unchanged.

    Returns:
        (n, 2) commands (v_x [m/s], yaw rate [rad/s]).
    """
    low = (cfg.lin_vel_x_range[0], cfg.ang_vel_yaw_range[0])
    high = (cfg.lin_vel_x_range[1], cfg.ang_vel_yaw_range[1])
    commands = apply_dead_band(sample_uniform(low, high, (n, VEL_CMD_DIM), generator, device), cfg)
    if cfg.turn_in_place_share <= 0.0:
        return commands
    extra = torch.rand((n, 3), generator=generator, device=device)  # (chosen, |yaw| fraction, sign)
    yaw_max = max(abs(cfg.ang_vel_yaw_range[0]), abs(cfg.ang_vel_yaw_range[1]))
    yaw_min = min(cfg.dead_band_ang_vel_yaw, yaw_max)
    magnitude = yaw_min + (yaw_max - yaw_min) * extra[:, 1]
    lo, hi = cfg.turn_lin_vel_x_range
    v_x = torch.zeros_like(magnitude)
    if hi > lo or lo > 0.0:  # drawn only then: the default's stream is unchanged
        v_x = lo + (hi - lo) * torch.rand((n,), generator=generator, device=device)
    turn = torch.stack((v_x, torch.where(extra[:, 2] < 0.5, -magnitude, magnitude)), dim=-1)
    return torch.where((extra[:, 0] < cfg.turn_in_place_share).unsqueeze(-1), turn, commands)


def resample_velocity_commands(commands: torch.Tensor, mask: torch.Tensor, cfg: VelocityCommandCfg,
                               generator: torch.Generator | None) -> torch.Tensor:
    """New commands for the envs selected by ``mask``; the others keep theirs.

    Draws a command for every env (static shapes), so the random stream does not depend on the mask.

    Args:
        commands: Current commands (N, 2).
        mask: Envs to resample (N,) bool.
        cfg: Velocity-command settings.
        generator: Source of randomness on the commands' device.

    Returns:
        A new (N, 2) tensor.
    """
    fresh = sample_velocity_commands(cfg, commands.shape[0], generator, commands.device)
    return torch.where(mask.unsqueeze(-1), fresh, commands)


def velocity_resample_due(episode_length: torch.Tensor, interval_steps: int) -> torch.Tensor:
    """Envs whose episode length is a multiple of the resampling period (N,) bool (reference code's rule).

    Args:
        episode_length: Policy steps since each env's reset (N,) int.
        interval_steps: Resampling period in policy steps (``EnvCfg.seconds_to_steps`` of the resampling time).
    """
    return torch.remainder(episode_length, interval_steps) == 0


def reset_resample_mask(reset: torch.Tensor, timed_out: torch.Tensor) -> torch.Tensor:
    """Envs that get a new velocity command when they reset: only those that timed out.

    Terminated envs keep their command, so a command that made the robot fail is tried again (reference code).
    An env that terminated on the very step it timed out counts as timed out; the env also passes the envs it
    resets for a non-finite state as ``timed_out`` (their command is not to blame).

    Args:
        reset: Envs being reset this step (N,) bool (terminated or timed out).
        timed_out: Envs that reached the time limit (N,) bool.

    Returns:
        (N,) bool.
    """
    return reset & timed_out


def is_zero_command(commands: torch.Tensor) -> torch.Tensor:
    """Envs commanded to stand still (N,) bool: both command components exactly zero (the dead band's output)."""
    return (commands == 0.0).all(dim=-1)


# ---------------------------------------------------------------------------------------------------------------------
# End-effector goal
# ---------------------------------------------------------------------------------------------------------------------


def path_points(start: torch.Tensor, end: torch.Tensor, num_points: int) -> torch.Tensor:
    """Points along the spherical linear interpolation start -> end, endpoints included, in Cartesian coordinates.

    Args:
        start: Start points (N, 3) as (l, p, y).
        end: End points (N, 3) as (l, p, y).
        num_points: Points per path (>= 2).

    Returns:
        (N, num_points, 3) Cartesian points in the goal frame [m].
    """
    t = torch.linspace(0.0, 1.0, num_points, device=start.device, dtype=start.dtype).view(1, num_points, 1)
    return sphere_to_cart(torch.lerp(start.unsqueeze(1), end.unsqueeze(1), t))


def path_collides(start: torch.Tensor, end: torch.Tensor, cfg: EEGoalCfg) -> torch.Tensor:
    """Whether a goal path passes through the robot-body box or below the underground limit.

    A path is ``cfg.rejection_points`` points of the spherical lerp start -> end; it collides when any point lies
    strictly inside the box (``collision_lower``, ``collision_upper``) or below ``underground_limit``.

    Args:
        start: Start points (N, 3) as (l, p, y).
        end: End points (N, 3) as (l, p, y).
        cfg: EE-goal settings.

    Returns:
        (N,) bool.
    """
    points = path_points(start, end, cfg.rejection_points)  # (N, K, 3)
    in_box = torch.ones_like(points[..., 0], dtype=torch.bool)  # (N, K)
    for axis, (lo, hi) in enumerate(zip(cfg.collision_lower, cfg.collision_upper, strict=True)):
        in_box = in_box & (points[..., axis] > lo) & (points[..., axis] < hi)
    underground = points[..., _AXIS_Z] < cfg.underground_limit  # (N, K)
    return (in_box | underground).any(dim=-1)


def sample_goal_spheres(cfg: EEGoalCfg, n: int, generator: torch.Generator | None,
                        device: torch.device | str) -> torch.Tensor:
    """Draw ``n`` goals uniformly in the (l, p, y) box of ``cfg``, without collision checks. Returns (n, 3).

    With ``cfg.low_goal_share`` > 0, that share of the goals (chosen at random) is drawn from the low box instead
    (``low_l_range`` x ``low_p_range`` x ``y_range``). The extra numbers are drawn only then, so the default draws
    the reference's stream unchanged.
    """
    low = (cfg.l_range[0], cfg.p_range[0], cfg.y_range[0])
    high = (cfg.l_range[1], cfg.p_range[1], cfg.y_range[1])
    goals = sample_uniform(low, high, (n, 3), generator, device)
    if cfg.low_goal_share <= 0.0:
        return goals
    chosen = torch.rand((n, 1), generator=generator, device=device) < cfg.low_goal_share
    low_goals = sample_uniform((cfg.low_l_range[0], cfg.low_p_range[0], cfg.y_range[0]),
                               (cfg.low_l_range[1], cfg.low_p_range[1], cfg.y_range[1]), (n, 3), generator, device)
    return torch.where(chosen, low_goals, goals)


def sample_goals_with_rejection(start: torch.Tensor, cfg: EEGoalCfg,
                                generator: torch.Generator | None) -> torch.Tensor:
    """Draw one end goal per env whose path from ``start`` avoids the body box and the ground.

    Every try draws a candidate for every env; envs without an accepted goal yet take it and are checked again.
    After ``cfg.rejection_tries`` tries an env keeps its last candidate even if its path collides.

    Args:
        start: Path starts (N, 3) as (l, p, y).
        cfg: EE-goal settings.
        generator: Source of randomness on ``start``'s device.

    Returns:
        (N, 3) goals as (l, p, y).
    """
    n = start.shape[0]
    goals = sample_goal_spheres(cfg, n, generator, start.device)
    accepted = ~path_collides(start, goals, cfg)
    for _ in range(cfg.rejection_tries - 1):
        candidates = sample_goal_spheres(cfg, n, generator, start.device)
        goals = torch.where(accepted.unsqueeze(-1), goals, candidates)
        accepted = accepted | ~path_collides(start, goals, cfg)
    return goals


def hold_goal_in_world(goal_sphere: torch.Tensor, anchor_pos: torch.Tensor, anchor_yaw: torch.Tensor,
                       base_pos: torch.Tensor, base_yaw: torch.Tensor, frame_height: float) -> torch.Tensor:
    """A goal given in a frozen goal frame (the anchor's), re-expressed in the base's current goal frame.

    Args:
        goal_sphere: Goals (N, 3) as (l, p, y) in the goal frame of the anchor pose.
        anchor_pos: Base positions (N, 3) where the goal frame froze [m] (only x, y are used).
        anchor_yaw: Base yaw (N,) where the goal frame froze [rad].
        base_pos: Current base positions (N, 3) [m].
        base_yaw: Current base yaw (N,) [rad].
        frame_height: World height of the goal-frame origin [m].

    Returns:
        (N, 3) the same world points as (l, p, y) in the current goal frame.
    """
    world = mu.goal_frame_to_world(sphere_to_cart(goal_sphere), anchor_pos, anchor_yaw, frame_height)
    return cart_to_sphere(mu.world_to_goal_frame(world, base_pos, base_yaw, frame_height))


class EEGoalCommand:
    """End-effector goal trajectories of N envs, in spherical coordinates of the goal frame.

    Each env moves its goal from ``start_sphere`` to ``end_sphere`` by linear interpolation of (l, p, y) over
    ``traj_steps`` policy steps, holds it for ``hold_steps``, then starts a new path from the old end. The
    durations are drawn once per env at construction and never change (reference code).

    The state tensors are public and updated in place, so their storage stays fixed (CUDA-graph friendly):

    - ``start_sphere``, ``end_sphere``, ``current_sphere``: (N, 3) as (l [m], p [rad], y [rad]);
    - ``timer``: (N,) int64 policy steps since the current path started;
    - ``traj_steps``, ``hold_steps``: (N,) float32 durations in policy steps.

    Construction leaves every env on a fresh path from ``cfg.init_start_sphere`` (as :meth:`reset` of all envs).
    """

    def __init__(self, cfg: EEGoalCfg, num_envs: int, policy_dt: float, generator: torch.Generator | None,
                 device: torch.device | str) -> None:
        """Draw the per-env durations and the first goals.

        Args:
            cfg: EE-goal settings.
            num_envs: Number of envs N.
            policy_dt: Policy step [s].
            generator: Source of randomness on ``device``; kept and used by every later draw.
            device: Device of the state tensors.
        """
        self.cfg = cfg
        self.num_envs = num_envs
        self.generator = generator
        self.device = torch.device(device)
        self.traj_steps = sample_uniform(cfg.traj_time_range[0], cfg.traj_time_range[1], (num_envs,), generator,
                                         device) / policy_dt
        self.hold_steps = sample_uniform(cfg.hold_time_range[0], cfg.hold_time_range[1], (num_envs,), generator,
                                         device) / policy_dt
        init = torch.tensor(cfg.init_start_sphere, dtype=torch.float32, device=self.device)
        self.start_sphere = init.expand(num_envs, 3).clone()
        self.end_sphere = init.expand(num_envs, 3).clone()
        self.current_sphere = init.expand(num_envs, 3).clone()
        self.timer = torch.zeros(num_envs, dtype=torch.int64, device=self.device)
        self.draw_only_when_due = self.device.type == "cpu"
        """Skip the draws of a step where no env starts a new path. It reads the mask on the host, which costs no
        device sync on the CPU, where the rejection sampling of every env every step was about 9 % of a training
        iteration of the ``cpu-mujoco`` preset; on a GPU (``False``) every step draws for all envs, with no host
        read, as the module docstring says."""
        self.reset(torch.ones(num_envs, dtype=torch.bool, device=self.device))

    def _new_paths(self, mask: torch.Tensor) -> None:
        """Start a new path in the envs of ``mask``: start <- end, a new collision-free end, timer 0.

        With :attr:`draw_only_when_due` (the default on the CPU) a step where no env is due draws nothing."""
        if self.draw_only_when_due and not bool(mask.any()):
            return
        new_start = torch.where(mask.unsqueeze(-1), self.end_sphere, self.start_sphere)
        new_end = sample_goals_with_rejection(new_start, self.cfg, self.generator)
        self.start_sphere.copy_(new_start)
        self.end_sphere.copy_(torch.where(mask.unsqueeze(-1), new_end, self.end_sphere))
        self.timer.masked_fill_(mask, 0)

    def _interpolate(self) -> None:
        """Set the current goal from the timer: lerp(start, end, clip(timer / traj_steps, 0, 1))."""
        t = torch.clamp(self.timer.to(torch.float32) / self.traj_steps, 0.0, 1.0)
        self.current_sphere.copy_(torch.lerp(self.start_sphere, self.end_sphere, t.unsqueeze(-1)))

    def step(self) -> None:
        """Advance one policy step (the reference code's order).

        The current goal is interpolated at the present timer, the timer is incremented, and envs whose timer
        exceeds traj_steps + hold_steps start a new path (their current goal is updated on the next step).
        """
        self._interpolate()
        self.timer.add_(1)
        self._new_paths(self.timer.to(torch.float32) > self.traj_steps + self.hold_steps)

    def reset(self, mask: torch.Tensor) -> None:
        """Start a new path in the envs of ``mask`` (N,) bool; their current goal becomes the path start."""
        self._new_paths(mask)
        self.current_sphere.copy_(torch.where(mask.unsqueeze(-1), self.start_sphere, self.current_sphere))

    def current_cart(self) -> torch.Tensor:
        """The current goals in Cartesian goal-frame coordinates (N, 3) [m] (a new tensor)."""
        return sphere_to_cart(self.current_sphere)
