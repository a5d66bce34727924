"""The scripted gripper and the bookkeeping of pick-up trials, batched over N trials (pure torch, no simulator).

The gripper follows the paper's script (supplementary, vision-guided tracking): while the EE has stayed within
``tolerance`` of the goal for ``dwell_s``, the fingers are commanded closed; otherwise they are commanded open. A
trial succeeds when the fingers are measured closed while the close command stands (so the EE is on the goal), no
later than ``time_limit_s`` after the trial began; its time to completion (TTC) is that moment. A trial fails when
the limit passes first or when the robot falls (the env ends its episode). A trial counts a self-collision when any
arm link touched the trunk or a leg at any step of it. The finger positions are those of the robot description a
:class:`TrialTracker` is given (``robot.finger_closed``, ``robot.finger_open``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Annotated

import torch

from confcheck import ConfigError, Range
from legged_manip.evaluate.checks import check_config
from legged_manip.math_utils import wrap_to_pi
from legged_manip.robot import RobotDescription

END_RUNNING, END_SUCCESS, END_TIME_LIMIT, END_FELL = 0, 1, 2, 3
"""Values of :attr:`TrialTracker.end`: still running, succeeded, ran out of time, fell (the env reset it)."""
END_NAMES: dict[int, str] = {END_RUNNING: "running", END_SUCCESS: "success", END_TIME_LIMIT: "time_limit",
                             END_FELL: "fell"}
"""Names of the end codes in the trial records."""


GRIPPER_PATH = "gripper"
"""Name of a :class:`GripperCfg` built alone in messages (``gripper.tolerance``)."""
MAX_CLOSED_MARGIN = 0.1
"""Bound of :attr:`GripperCfg.closed_margin` declared without a robot [m]; the robot's finger stroke bounds it
further (:func:`check_gripper_for_robot`)."""


@dataclass(kw_only=True, frozen=True)
class GripperCfg:
    """The scripted gripper and the success rule of a pick-up trial."""

    tolerance: Annotated[float, Range(0.0, 1.0, low_open=True)] = 0.05
    """The EE counts as on the goal within this distance [m]."""
    dwell_s: Annotated[float, Range(0.0, 3600.0)] = 1.0
    """Time the EE must stay on the goal before the fingers close [s] (paper supplementary: 1 s)."""
    time_limit_s: Annotated[float, Range(0.0, 3600.0, low_open=True)] = 20.0
    """A trial fails when the fingers have not closed on the goal this long after it began [s]."""
    closed_margin: Annotated[float, Range(0.0, MAX_CLOSED_MARGIN)] = 0.002
    """The fingers count as closed within this of their closed slide position [m]; at most the robot's finger stroke
    (``finger_open - finger_closed``), checked where the robot is known (:func:`check_gripper_for_robot`)."""

    def __post_init__(self) -> None:
        """Check the declared bounds (names ``gripper.*``; left to the root inside ``deferred_checks``)."""
        check_config(self, GRIPPER_PATH, part=True)


def check_gripper_for_robot(cfg: GripperCfg, robot: RobotDescription, path: str = GRIPPER_PATH) -> None:
    """Check the fields of ``cfg`` whose range depends on the robot: ``closed_margin`` within the finger stroke.

    Args:
        cfg: The gripper settings.
        robot: The robot the trials run on.
        path: The dotted name of ``cfg`` in messages (``"gripper"``, ``"pickup.gripper"``).

    Raises:
        ConfigError: naming the field, its allowed range and the robot.
    """
    stroke = robot.finger_open - robot.finger_closed
    if not 0.0 <= cfg.closed_margin <= stroke:
        raise ConfigError(f"{path}.closed_margin: {cfg.closed_margin!r} is outside the allowed range "
                          f"[0.0, {stroke:.4g}] m of robot {robot.name!r} (its finger stroke, finger_open "
                          f"{robot.finger_open} - finger_closed {robot.finger_closed})")


class ScriptedGripper:
    """The paper's gripper script for N worlds: close after ``dwell_steps`` consecutive steps within ``tolerance``
    of the goal, open as soon as the EE leaves it."""

    def __init__(self, tolerance: float, dwell_steps: int, num_envs: int, device: torch.device | str = "cpu") -> None:
        """Fingers open, no time on the goal yet."""
        self.tolerance = tolerance
        self.dwell_steps = dwell_steps
        self.on_goal_steps = torch.zeros(num_envs, dtype=torch.long, device=device)
        """(N,) consecutive steps the EE has been within the tolerance."""

    def update(self, ee_error: torch.Tensor) -> torch.Tensor:
        """Count this step's EE error (N,) [m]; returns the finger command (N,) bool, True: close."""
        on_goal = ee_error <= self.tolerance
        self.on_goal_steps = torch.where(on_goal, self.on_goal_steps + 1, torch.zeros_like(self.on_goal_steps))
        return self.on_goal_steps >= self.dwell_steps

    def reset(self, mask: torch.Tensor) -> None:
        """Open the fingers of the worlds in ``mask`` (N,) bool and restart their count."""
        self.on_goal_steps = self.on_goal_steps.masked_fill(mask, 0)


class TrialTracker:
    """State machine of N simultaneous trials, advanced once per control step of ``dt`` seconds.

    Call :meth:`update` after every step with the EE distance to the goal, the measured finger slide, whether an
    arm link touched the trunk or a leg, and whether the env ended the episode; it returns the finger command.
    Per-trial results: :attr:`end` (``END_*``), :attr:`ttc_s` (NaN unless successful), :attr:`self_collision`,
    :attr:`min_error` and :attr:`final_error` [m], :attr:`close_commands` (how often the fingers were told to close),
    :attr:`longest_on_goal_steps` (the longest hold within the tolerance).
    With :meth:`update_base` called every step as well, :attr:`base_travel` [m] and :attr:`base_yaw_change` [rad]:
    how far the base went on the ground and turned from where it stood when the trial began, at the trial's last step
    (a robot that walks or turns away from a goal fixed in the world shows here).
    """

    def __init__(self, cfg: GripperCfg, robot: RobotDescription, num_trials: int, dt: float,
                 device: torch.device | str = "cpu", contact_pair_names: Sequence[str] = ()) -> None:
        """All trials start now, running, fingers open.

        Args:
            cfg: The gripper script and the success rule.
            robot: The robot of the trials (its closed finger position).
            num_trials: Trials N.
            dt: Control step [s].
            device: Torch device of the per-trial tensors.
            contact_pair_names: Names of the (arm link, body) pairs whose contacts :meth:`update_contact_pairs`
                reports, in its column order; empty: the records name no pairs.

        Raises:
            ConfigError: when ``cfg.closed_margin`` exceeds the robot's finger stroke.
        """
        check_gripper_for_robot(cfg, robot)
        self.cfg = cfg
        self.robot = robot
        """The robot description of the trials."""
        self.dt = dt
        self.num_trials = num_trials
        self.dwell_steps = math.ceil(cfg.dwell_s / dt - 1e-6)
        """Consecutive steps on the goal before the close command (50 for 1 s at 50 Hz)."""
        self.limit_steps = math.ceil(cfg.time_limit_s / dt - 1e-6)
        """Steps a trial may last."""
        n, dev = num_trials, torch.device(device)
        self.steps = 0
        self.script = ScriptedGripper(cfg.tolerance, self.dwell_steps, n, dev)
        self.close_cmd = torch.zeros(n, dtype=torch.bool, device=dev)
        self.end = torch.full((n,), END_RUNNING, dtype=torch.long, device=dev)
        self.ttc_s = torch.full((n,), math.nan, device=dev)
        self.self_collision = torch.zeros(n, dtype=torch.bool, device=dev)
        self.first_collision_s = torch.full((n,), math.nan, device=dev)
        self.min_error = torch.full((n,), math.inf, device=dev)
        self.final_error = torch.full((n,), math.nan, device=dev)
        self.close_commands = torch.zeros(n, dtype=torch.long, device=dev)
        self.longest_on_goal_steps = torch.zeros(n, dtype=torch.long, device=dev)
        """(N,) the longest run of consecutive steps the EE stayed within the tolerance while the trial ran: a failed
        trial with a run shorter than the dwell reached its goal without holding it."""
        self.base_start: tuple[torch.Tensor, torch.Tensor] | None = None
        """(xy (N, 2) [m], yaw (N,) [rad]) of the base when the trials began (the first :meth:`update_base`)."""
        self.base_travel = torch.full((n,), math.nan, device=dev)
        self.base_yaw_change = torch.full((n,), math.nan, device=dev)
        self.closest_error = torch.full((n,), math.inf, device=dev)
        self.closest_arm_action = torch.full((n, robot.num_arm_joints), math.nan, device=dev)
        """(N, arm joints) the arm's actions in the step of the trial's closest approach (NaN without
        :meth:`update_closest`): at +-1 the arm was at the edge of its action range there."""
        self.closest_base_pitch = torch.full((n,), math.nan, device=dev)
        """(N,) the base's pitch [rad] (nose down positive) in the step of the closest approach."""
        self.contact_pair_names = tuple(contact_pair_names)
        self.contact_pairs_seen = torch.zeros(n, len(self.contact_pair_names), dtype=torch.bool, device=dev)
        """(N, P) bool: the pairs of :attr:`contact_pair_names` that touched while the trial ran."""

    @property
    def running(self) -> torch.Tensor:
        """(N,) bool: trials not yet ended."""
        return self.end == END_RUNNING

    @property
    def done(self) -> bool:
        """Every trial has ended."""
        return not bool(self.running.any())

    def update(self, ee_error: torch.Tensor, finger_pos: torch.Tensor, collided: torch.Tensor,
               fell: torch.Tensor) -> torch.Tensor:
        """Account for the step just simulated and return the finger command for the next one.

        Args:
            ee_error: (N,) EE distance to the goal after the step [m].
            finger_pos: (N,) measured slide of the first finger joint [m] (``robot.finger_closed`` closed,
                ``robot.finger_open`` open).
            collided: (N,) bool, an arm link touched the trunk or a leg during the step.
            fell: (N,) bool, the env ended the episode in this step (its state is already reset: other inputs of
                these trials are ignored).

        Returns:
            (N,) bool: close the fingers (True) or open them, for the running trials; ended trials keep theirs.
        """
        cfg = self.cfg
        self.steps += 1
        t = self.steps * self.dt
        run = self.running
        # A fall ends the trial before anything else of this step counts (the state is the reset one).
        fell_now = run & fell
        self.end[fell_now] = END_FELL
        run = run & ~fell_now
        # Self-collisions and errors of the running trials.
        new_collision = run & collided & ~self.self_collision
        self.first_collision_s[new_collision] = t
        self.self_collision |= run & collided
        self.min_error = torch.where(run, torch.minimum(self.min_error, ee_error), self.min_error)
        self.final_error = torch.where(run, ee_error, self.final_error)
        # Success: the fingers closed while the close command stood (issued after the dwell on the goal).
        closed = finger_pos <= self.robot.finger_closed + cfg.closed_margin
        on_goal = ee_error <= cfg.tolerance
        success = run & self.close_cmd & closed & on_goal
        self.end[success] = END_SUCCESS
        self.ttc_s[success] = t
        run = run & ~success
        # The time limit.
        timed_out = run & (self.steps >= self.limit_steps)
        self.end[timed_out] = END_TIME_LIMIT
        run = run & ~timed_out
        # The gripper script: close after the dwell on the goal, open when off it.
        command = self.script.update(ee_error)
        self.longest_on_goal_steps = torch.where(run, torch.maximum(self.longest_on_goal_steps,
                                                                    self.script.on_goal_steps),
                                                 self.longest_on_goal_steps)
        self.close_commands += (run & command & ~self.close_cmd).long()
        self.close_cmd = torch.where(run, command, self.close_cmd)
        return self.close_cmd.clone()

    def update_base(self, xy: torch.Tensor, yaw: torch.Tensor, running: torch.Tensor) -> None:
        """Account for the base pose after a step: the first call stores the start, later calls the distance and the
        turn from it of the trials in ``running``.

        Args:
            xy: (N, 2) base position on the ground [m].
            yaw: (N,) base yaw [rad].
            running: (N,) bool, the trials that ran through the step and did not fall in it (a fallen world's state
                is the reset one).
        """
        if self.base_start is None:
            self.base_start = (xy.clone(), yaw.clone())
            return
        start_xy, start_yaw = self.base_start
        self.base_travel = torch.where(running, (xy - start_xy).norm(dim=-1), self.base_travel)
        self.base_yaw_change = torch.where(running, wrap_to_pi(yaw - start_yaw), self.base_yaw_change)

    def update_contact_pairs(self, pairs: torch.Tensor, running: torch.Tensor) -> None:
        """Note the (arm link, body) pairs (N, P) bool that touched in the step just simulated, for the trials of
        ``running`` (N,) bool (those running through the step that did not fall in it)."""
        self.contact_pairs_seen |= pairs & running.unsqueeze(-1)

    def update_closest(self, ee_error: torch.Tensor, arm_action: torch.Tensor, base_pitch: torch.Tensor,
                       running: torch.Tensor) -> None:
        """Keep the arm's actions (N, arm joints) and the base pitch (N,) [rad] of the step in which each trial of
        ``running`` (N,) bool came closest to its goal (``ee_error`` (N,) [m]): how the policy reached, or failed to
        reach, at its best moment (an arm action at +-1 cannot reach further; a pitching base helps it)."""
        closer = running & (ee_error < self.closest_error)
        self.closest_error = torch.where(closer, ee_error, self.closest_error)
        self.closest_arm_action = torch.where(closer.unsqueeze(-1), arm_action, self.closest_arm_action)
        self.closest_base_pitch = torch.where(closer, base_pitch, self.closest_base_pitch)

    def records(self) -> list[dict[str, object]]:
        """One dict per trial: ``end``, ``success``, ``ttc_s`` (None unless successful), ``self_collision``,
        ``first_collision_s``, ``min_error_m``, ``final_error_m``, ``close_commands``, ``longest_on_goal_s`` (the
        longest time the EE stayed within the tolerance, against the dwell the close needs), ``base_travel_m`` and
        ``base_yaw_change_rad`` (None without :meth:`update_base`), ``collision_pairs`` (the names of the pairs that
        touched, ``arm link-body``; None without :attr:`contact_pair_names`), ``closest_arm_action`` (``{arm joint:
        action}``) and ``closest_base_pitch_rad`` (None without :meth:`update_closest`)."""
        out: list[dict[str, object]] = []
        for i in range(self.num_trials):
            ttc, first, final = float(self.ttc_s[i]), float(self.first_collision_s[i]), float(self.final_error[i])
            out.append({
                "end": END_NAMES[int(self.end[i])], "success": int(self.end[i]) == END_SUCCESS,
                "ttc_s": None if math.isnan(ttc) else round(ttc, 4),
                "self_collision": bool(self.self_collision[i]),
                "first_collision_s": None if math.isnan(first) else round(first, 4),
                "min_error_m": round(float(self.min_error[i]), 5),
                "final_error_m": None if math.isnan(final) else round(final, 5),
                "close_commands": int(self.close_commands[i]),
                "longest_on_goal_s": round(int(self.longest_on_goal_steps[i]) * self.dt, 4),
                "base_travel_m": _rounded(self.base_travel[i]),
                "base_yaw_change_rad": _rounded(self.base_yaw_change[i]),
                "collision_pairs": None if not self.contact_pair_names else
                [name for name, seen in zip(self.contact_pair_names, self.contact_pairs_seen[i].tolist(), strict=True)
                 if seen],
                "closest_arm_action": None if math.isnan(float(self.closest_base_pitch[i])) else
                {name: round(float(a), 3) for name, a in zip(self.robot.arm_joints, self.closest_arm_action[i].tolist(),
                                                             strict=True)},
                "closest_base_pitch_rad": _rounded(self.closest_base_pitch[i]),
            })
        return out


def _rounded(value: torch.Tensor, digits: int = 4) -> float | None:
    """A 0-dim tensor as a rounded float for a record; None for NaN (not measured)."""
    v = float(value)
    return None if math.isnan(v) else round(v, digits)
