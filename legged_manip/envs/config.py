"""Configuration of the whole-body task: control, commands, rewards, termination, randomization and resets.

Every config is a frozen, keyword-only dataclass validated at construction: a bad value raises ``ConfigError``
naming the field by its dotted path inside :class:`EnvCfg` (for example ``commands.ee.l_range``). Variants are
built with ``dataclasses.replace`` in the task factories (``legged_manip/tasks``), never by mutation.

Sources of defaults: "paper" is the supplementary material of Fu, Cheng, Pathak (CoRL 2022); "reference code" is
the authors' public implementation (``MarkFzp/Deep-Whole-Body-Control``); "ours" marks a choice of this project.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

from legged_manip import robot
from legged_manip.sim.config import SimCfg
from legged_manip.validation import (
    ConfigError,
    check_choice,
    check_field_types,
    check_number,
    check_range,
    check_vector,
)


def _freeze_sequences(cfg: Any) -> None:
    """Turn list-valued fields into tuples so that a frozen config holds no mutable containers."""
    for f in dataclasses.fields(cfg):
        value = getattr(cfg, f.name)
        if isinstance(value, list):
            object.__setattr__(cfg, f.name, tuple(value))


def _check_time_range(name: str, value: Any, *, positive: bool) -> None:
    """Check a (min, max) duration pair [s]: non-negative (strictly positive when ``positive``), min <= max."""
    check_range(name, value, low=0.0, high=3600.0)
    if positive and value[0] <= 0.0:
        raise ConfigError(f"{name}: {value[0]!r} must be > 0 (it divides a timer)")


@dataclass(kw_only=True, frozen=True)
class ControlCfg:
    """Action interface: joint target = default + action x delta range (x motor strength), delayed and clipped."""

    leg_delta_range: tuple[float, ...] = (0.45,) * robot.NUM_LEG_JOINTS
    """Leg action scale [rad per unit action], 12 values in policy order FR, FL, RR, RL x (hip, thigh, calf)
    (paper supplementary section 3: 0.45 on every leg joint)."""
    arm_delta_range: tuple[float, ...] = (2.1, 1.0, 1.0, 2.1, 1.7, 2.1)
    """Arm action scale [rad per unit action]: waist, shoulder, elbow, forearm_roll, wrist_angle, wrist_rotate
    (paper supplementary section 3)."""
    action_delay: int = 2
    """Policy steps between a policy output and the step it is applied in (reference code: 2, i.e. 40 ms)."""
    action_clip: float = 100.0
    """Actions are clipped to [-clip, clip] before use (reference code: 100, effectively unclipped)."""

    def __post_init__(self) -> None:
        """Validate every field."""
        _freeze_sequences(self)
        check_field_types(self, "control.")
        check_vector("control.leg_delta_range", self.leg_delta_range, robot.NUM_LEG_JOINTS, low=0.0, high=10.0)
        check_vector("control.arm_delta_range", self.arm_delta_range, robot.NUM_ARM_JOINTS, low=0.0, high=10.0)
        check_number("control.action_delay", self.action_delay, low=0, high=100, integer=True)
        check_number("control.action_clip", self.action_clip, low=0.0, low_inclusive=False)

    @property
    def action_scale(self) -> tuple[float, ...]:
        """The 18 action scales [rad per unit action] in policy order: legs, then arm."""
        return self.leg_delta_range + self.arm_delta_range


@dataclass(kw_only=True, frozen=True)
class VelocityCommandCfg:
    """Base velocity command (v_x, yaw rate), resampled on a fixed period, with a dead band to standing."""

    lin_vel_x_range: tuple[float, float] = (0.0, 0.9)
    """Forward velocity command range [m/s] (reference code: [0, 0.9]; forward walking only)."""
    ang_vel_yaw_range: tuple[float, float] = (-1.0, 1.0)
    """Yaw-rate command range [rad/s] (reference code: [-1, 1])."""
    resampling_time: float = 3.0
    """Commands are resampled every this many seconds of episode time (reference code: 3 s)."""
    dead_band_lin_vel_x: float = 0.3
    """The whole command is zeroed unless v_x > this [m/s] or |yaw rate| > ``dead_band_ang_vel_yaw``
    (reference code: 0.3)."""
    dead_band_ang_vel_yaw: float = 0.6
    """Yaw-rate half of the dead band [rad/s] (reference code: 0.6)."""

    def __post_init__(self) -> None:
        """Validate every field."""
        _freeze_sequences(self)
        check_field_types(self, "commands.velocity.")
        check_range("commands.velocity.lin_vel_x_range", self.lin_vel_x_range, low=-10.0, high=10.0)
        check_range("commands.velocity.ang_vel_yaw_range", self.ang_vel_yaw_range, low=-10.0, high=10.0)
        check_number("commands.velocity.resampling_time", self.resampling_time, low=0.0, low_inclusive=False)
        check_number("commands.velocity.dead_band_lin_vel_x", self.dead_band_lin_vel_x, low=0.0)
        check_number("commands.velocity.dead_band_ang_vel_yaw", self.dead_band_ang_vel_yaw, low=0.0)


@dataclass(kw_only=True, frozen=True)
class EEGoalCfg:
    """End-effector position goal: spherical (l, p, y) in the goal frame, lerped start to end, then held."""

    l_range: tuple[float, float] = (0.2, 0.7)
    """Goal radius range [m] (reference code: [0.2, 0.7])."""
    p_range: tuple[float, float] = (-2.0 * math.pi / 5.0, math.pi / 5.0)
    """Goal pitch (elevation, positive up) range [rad] (reference code: [-2 pi/5, pi/5])."""
    y_range: tuple[float, float] = (-3.0 * math.pi / 5.0, 3.0 * math.pi / 5.0)
    """Goal yaw range [rad], positive to the left (reference code: [-3 pi/5, 3 pi/5])."""
    traj_time_range: tuple[float, float] = (1.0, 3.0)
    """Per-env duration of the start-to-end interpolation [s], sampled once (reference code: [1, 3])."""
    hold_time_range: tuple[float, float] = (0.5, 2.0)
    """Per-env time the end goal is held before the next one [s], sampled once (reference code: [0.5, 2])."""
    frame_height: float = 0.53
    """World height of the goal-frame origin [m] (paper supplementary section 3: 0.53)."""
    collision_lower: tuple[float, float, float] = (-0.2, -0.15, -0.515)
    """Lower corner of the robot-body box in the goal frame [m]; goal paths through the box are rejected
    (reference code: [-0.2, -0.15, -0.35 - 0.165])."""
    collision_upper: tuple[float, float, float] = (0.3, 0.15, -0.115)
    """Upper corner of the robot-body box in the goal frame [m] (reference code: [0.3, 0.15, 0.05 - 0.165])."""
    underground_limit: float = -0.57
    """Goal paths with a point below this goal-frame height [m] are rejected (reference code: -0.57)."""
    rejection_tries: int = 10
    """Samples drawn per goal before keeping the last one even if its path collides (reference code: 10)."""
    rejection_points: int = 10
    """Points checked along each start-to-end path, endpoints included (reference code: 10)."""
    init_start_sphere: tuple[float, float, float] = (0.0, 0.0, 0.0)
    """Start (l, p, y) of the very first goal path, before any goal exists (reference code: zeros)."""

    def __post_init__(self) -> None:
        """Validate every field."""
        _freeze_sequences(self)
        check_field_types(self, "commands.ee.")
        check_range("commands.ee.l_range", self.l_range, low=0.0, high=5.0)
        check_range("commands.ee.p_range", self.p_range, low=-math.pi / 2.0, high=math.pi / 2.0)
        check_range("commands.ee.y_range", self.y_range, low=-math.pi, high=math.pi)
        _check_time_range("commands.ee.traj_time_range", self.traj_time_range, positive=True)
        _check_time_range("commands.ee.hold_time_range", self.hold_time_range, positive=False)
        check_number("commands.ee.frame_height", self.frame_height, low=0.0, high=10.0)
        check_vector("commands.ee.collision_lower", self.collision_lower, 3, low=-10.0, high=10.0)
        check_vector("commands.ee.collision_upper", self.collision_upper, 3, low=-10.0, high=10.0)
        for axis, (lo, hi) in enumerate(zip(self.collision_lower, self.collision_upper, strict=True)):
            if lo >= hi:
                raise ConfigError(f"commands.ee.collision_upper[{axis}]: {hi!r} must be > collision_lower[{axis}] "
                                  f"{lo!r} (the box must be non-empty)")
        check_number("commands.ee.underground_limit", self.underground_limit, low=-10.0, high=10.0)
        check_number("commands.ee.rejection_tries", self.rejection_tries, low=1, high=1000, integer=True)
        check_number("commands.ee.rejection_points", self.rejection_points, low=2, high=1000, integer=True)
        check_vector("commands.ee.init_start_sphere", self.init_start_sphere, 3, low=-10.0, high=10.0)


@dataclass(kw_only=True, frozen=True)
class CommandsCfg:
    """The two commands of the unified policy."""

    velocity: VelocityCommandCfg = field(default_factory=VelocityCommandCfg)
    """Base velocity command (locomotion)."""
    ee: EEGoalCfg = field(default_factory=EEGoalCfg)
    """End-effector position goal (manipulation)."""

    def __post_init__(self) -> None:
        """Validate every field."""
        check_field_types(self, "commands.")


REWARD_WEIGHT_FIELDS: tuple[str, ...] = (
    "tracking_lin_vel_x_l1",
    "tracking_ang_vel_yaw_exp",
    "survive",
    "energy_square",
    "hip_action_l2",
    "foot_contacts_z",
    "tracking_ee_sphere",
    "arm_energy_abs_sum",
)
"""The fields of :class:`RewardsCfg` that are term weights (one per reward term, named as the term)."""


@dataclass(kw_only=True, frozen=True)
class RewardsCfg:
    """Weights of the reward terms of the two streams (reference code; the paper's reward table is unavailable).

    Each stream is sum(weight x term) / ``divisor``, not multiplied by dt. A zero weight drops the term.
    """

    tracking_lin_vel_x_l1: float = 0.5
    """Loco: |v_x^cmd| - |v_x^cmd - v_x| (reference code: 0.5)."""
    tracking_ang_vel_yaw_exp: float = 0.15
    """Loco: exp(-|w^cmd - w_z| / sigma) (reference code: 0.15)."""
    survive: float = 0.2
    """Loco: 1 per step (reference code: 0.2)."""
    energy_square: float = -6e-5
    """Loco: sum over the 12 leg joints of (tau q_dot)^2 [W^2] (reference code: -6e-5)."""
    hip_action_l2: float = -0.01
    """Loco: sum of the squared applied actions of the 4 hip joints (reference code: -0.01)."""
    foot_contacts_z: float = -1e-4
    """Loco: sum over the 4 feet of the squared foot-frame contact force z [N^2] (reference code: -1e-4)."""
    tracking_ee_sphere: float = 0.55
    """Manip: exp(-sum_k w_k |ee_k - goal_k|) in spherical coordinates (reference code: 0.55)."""
    arm_energy_abs_sum: float = -0.004
    """Manip: sum over the 6 arm joints of |tau q_dot| [W] (reference code: -0.004)."""
    divisor: float = 100.0
    """Each stream is divided by this (reference code: 100)."""
    yaw_tracking_sigma: float = 1.0
    """Scale of the yaw-rate tracking exponent [rad/s] (reference code: ``tracking_sigma`` 1)."""
    sphere_error_weights: tuple[float, float, float] = (2.0, 1.0 / (3.0 * math.pi / 5.0), 1.0 / (6.0 * math.pi / 5.0))
    """Weights of the (l [1/m], p [1/rad], y [1/rad]) errors in the EE tracking exponent
    (reference code: 1 / (0.7 - 0.2), 1 / (3 pi/5), 1 / (6 pi/5))."""
    positive_streams: tuple[str, ...] = ("loco",)
    """Streams clipped at 0 per step, after the sum (ours, as legged_gym's ``only_positive_rewards``; reference
    code: none). With the reference weights, an untrained policy's foot-force and energy penalties make the
    per-step loco reward negative, so ending an episode early pays; clipped, surviving never costs. Pass ``()``
    for the literal reference streams (``docs/fidelity.md``)."""
    penalty_ramp_steps: int = 8000
    """Policy steps of the env over which every negative-weight term ramps in linearly from 0 to its weight (ours:
    200 iterations of the paper preset's 40 steps; 0 gives the reference code's full weights from the start). Under
    the initial exploration noise the foot-force and energy terms cost about 1.7 per step against a 0.002 survival
    bonus (``python -m legged_manip.diagnose``), which hides what surviving is worth. ``train --resume`` restores
    the count from the iteration."""

    def __post_init__(self) -> None:
        """Validate every field."""
        _freeze_sequences(self)
        check_field_types(self, "rewards.")
        for name in REWARD_WEIGHT_FIELDS:
            check_number(f"rewards.{name}", getattr(self, name), low=-1e6, high=1e6)
        check_number("rewards.divisor", self.divisor, low=0.0, low_inclusive=False)
        check_number("rewards.yaw_tracking_sigma", self.yaw_tracking_sigma, low=0.0, low_inclusive=False)
        check_vector("rewards.sphere_error_weights", self.sphere_error_weights, 3, low=0.0, high=1e6)
        for i, stream in enumerate(self.positive_streams):
            if stream not in ("manip", "loco"):
                raise ConfigError(f"rewards.positive_streams[{i}]: {stream!r} is not one of ['manip', 'loco']")
        check_number("rewards.penalty_ramp_steps", self.penalty_ramp_steps, low=0, high=10**9, integer=True)


@dataclass(kw_only=True, frozen=True)
class TerminationCfg:
    """Early termination: the base too low, a counter-productive tilt, or the episode's time limit."""

    base_height: float = 0.28
    """Terminate when the base is lower than this above the terrain under it [m] (paper supplementary
    section 3: 0.28)."""
    roll_limit: float = 0.2
    """Roll beyond this [rad], away from the EE goal's side, terminates (paper supplementary section 3: 0.2)."""
    pitch_limit: float = 0.2
    """Pitch beyond this [rad], away from the EE goal's elevation, terminates (paper supplementary section 3)."""
    episode_length_s: float = 20.0
    """Episode time limit [s] (paper supplementary section 3: 1000 steps at 50 Hz)."""
    tilt_reference: str = "ground"
    """What roll and pitch are measured against for the tilt rule: ``"ground"``, the plane of the ground under the
    four feet (ours: on the paper's rough ground a robot standing still is tilted past 0.2 rad by the slope alone,
    measured 2026-12-16), or ``"world"``, the horizontal (paper; identical on flat ground)."""

    def __post_init__(self) -> None:
        """Validate every field."""
        check_field_types(self, "termination.")
        check_number("termination.base_height", self.base_height, low=0.0, high=10.0)
        check_number("termination.roll_limit", self.roll_limit, low=0.0, low_inclusive=False, high=math.pi)
        check_number("termination.pitch_limit", self.pitch_limit, low=0.0, low_inclusive=False, high=math.pi)
        check_number("termination.episode_length_s", self.episode_length_s, low=0.0, low_inclusive=False)
        check_choice("termination.tilt_reference", self.tilt_reference, ("ground", "world"))


@dataclass(kw_only=True, frozen=True)
class RandomizationCfg:
    """Domain randomization, sampled once per env at creation, and periodic pushes (reference code)."""

    randomize_friction: bool = True
    """Randomize the friction coefficient of the robot's contacts; off: the ground's nominal value."""
    friction_range: tuple[float, float] = (0.25, 2.0)
    """Effective friction coefficient range (reference code's U[-0.5, 3] averaged with the ground's 1.0)."""
    randomize_added_mass: bool = True
    """Add a random mass to the base; off: 0."""
    added_mass_range: tuple[float, float] = (-0.5, 2.5)
    """Mass added to the base [kg] (reference code: [-0.5, 2.5])."""
    randomize_com_offset: bool = True
    """Shift the base's centre of mass; off: no shift."""
    com_offset_range: tuple[float, float] = (-0.15, 0.15)
    """Base centre-of-mass offset per axis x, y, z [m] (reference code: [-0.15, 0.15])."""
    randomize_payload: bool = True
    """Add a random payload at the end effector; off: 0."""
    payload_range: tuple[float, float] = (0.0, 0.1)
    """Mass added to the end effector [kg] (reference code: [0, 0.1])."""
    randomize_motor_strength: bool = True
    """Scale each joint's action offset by a random motor strength; off: 1."""
    motor_strength_range: tuple[float, float] = (0.7, 1.3)
    """Motor-strength factor of each of the 18 driven joints (reference code: [0.7, 1.3], legs and arm)."""
    push_robots: bool = True
    """Periodically set the base's horizontal velocity to a random value."""
    push_interval_s: float = 3.0
    """Time between pushes [s] (reference code: 3)."""
    push_vel_range: tuple[float, float] = (-0.5, 0.5)
    """Base v_x and v_y set by a push [m/s], each axis (reference code: [-0.5, 0.5])."""
    push_standing_scale: float = 2.5
    """Push velocity factor for envs whose velocity command is zero (reference code: 2.5)."""

    def __post_init__(self) -> None:
        """Validate every field."""
        _freeze_sequences(self)
        check_field_types(self, "randomization.")
        check_range("randomization.friction_range", self.friction_range, low=0.0, high=10.0)
        check_range("randomization.added_mass_range", self.added_mass_range, low=-10.0, high=100.0)
        check_range("randomization.com_offset_range", self.com_offset_range, low=-1.0, high=1.0)
        check_range("randomization.payload_range", self.payload_range, low=0.0, high=100.0)
        check_range("randomization.motor_strength_range", self.motor_strength_range, low=0.0, high=10.0)
        check_number("randomization.push_interval_s", self.push_interval_s, low=0.0, low_inclusive=False)
        check_range("randomization.push_vel_range", self.push_vel_range, low=-10.0, high=10.0)
        check_number("randomization.push_standing_scale", self.push_standing_scale, low=0.0, high=100.0)


@dataclass(kw_only=True, frozen=True)
class ResetCfg:
    """Initial state of an env at reset (reference code)."""

    joint_pos_scale_range: tuple[float, float] = (0.8, 1.2)
    """Each joint starts at default x U[min, max] (reference code: [0.8, 1.2]; zero-default joints stay 0)."""
    root_vel_range: tuple[float, float] = (-0.1, 0.1)
    """Each of the 6 root velocity components starts at U[min, max] [m/s, rad/s] (reference code)."""
    xy_perturb_range: tuple[float, float] = (-0.5, 0.5)
    """The base starts at the env origin plus U[min, max] in x and in y [m] (reference code)."""
    max_footprint_spread: float = 0.03
    """Spawn spots are redrawn (up to ``spawn_tries`` times) while the ground under the base and the four feet
    spans more than this [m] (ours: dropped onto a steeper spot, a robot lands on one or two feet and can tip
    over before the policy acts). Walking, it still meets all of the terrain."""
    spawn_tries: int = 10
    """Draws of a spawn spot per reset (the last one is kept)."""
    base_height: float = 0.33
    """Initial base height [m] above the highest ground under the base and the four feet. Ours: the reference code
    drops the robot from 0.42 m, whose landing dips below the paper's 0.28 m height termination on this model;
    0.33 m is 1 cm above the nominal standing height (robot_facts B.1: 0.32 m)."""

    def __post_init__(self) -> None:
        """Validate every field."""
        _freeze_sequences(self)
        check_field_types(self, "reset.")
        check_range("reset.joint_pos_scale_range", self.joint_pos_scale_range, low=0.0, high=10.0)
        check_range("reset.root_vel_range", self.root_vel_range, low=-10.0, high=10.0)
        check_range("reset.xy_perturb_range", self.xy_perturb_range, low=-100.0, high=100.0)
        check_number("reset.base_height", self.base_height, low=0.0, low_inclusive=False, high=10.0)
        check_number("reset.max_footprint_spread", self.max_footprint_spread, low=0.0, low_inclusive=False)
        check_number("reset.spawn_tries", self.spawn_tries, low=1, high=1000, integer=True)


@dataclass(kw_only=True, frozen=True)
class EnvCfg:
    """The whole-body task: simulation plus every task-side setting."""

    sim: SimCfg = field(default_factory=SimCfg)
    """The batched simulation (worlds, device, timing, PD, terrain, contacts)."""
    control: ControlCfg = field(default_factory=ControlCfg)
    """Action interface."""
    commands: CommandsCfg = field(default_factory=CommandsCfg)
    """Velocity and EE commands."""
    rewards: RewardsCfg = field(default_factory=RewardsCfg)
    """Reward weights of both streams."""
    termination: TerminationCfg = field(default_factory=TerminationCfg)
    """Early termination and the time limit."""
    randomization: RandomizationCfg = field(default_factory=RandomizationCfg)
    """Domain randomization and pushes."""
    reset: ResetCfg = field(default_factory=ResetCfg)
    """Reset state distribution."""
    history_length: int = 10
    """Frames of s_t kept for the adaptation module (paper Algorithm 1: s_{t-10:t-1})."""

    def __post_init__(self) -> None:
        """Validate every field."""
        check_field_types(self, "")
        check_number("history_length", self.history_length, low=1, high=1000, integer=True)

    @property
    def policy_dt(self) -> float:
        """Policy step [s] (from ``sim``)."""
        return self.sim.policy_dt

    def seconds_to_steps(self, seconds: float) -> int:
        """The number of policy steps closest to ``seconds`` [s], at least 1."""
        return max(1, round(seconds / self.sim.policy_dt))

    @property
    def max_episode_length(self) -> int:
        """Episode time limit in policy steps: ceil(episode_length_s / policy_dt) (1000 for 20 s at 50 Hz)."""
        # The small tolerance keeps 20 / 0.02 at 1000 despite floating-point error
        return max(1, math.ceil(self.termination.episode_length_s / self.sim.policy_dt - 1e-6))

    @property
    def velocity_resampling_steps(self) -> int:
        """Velocity-command resampling period in policy steps (150 for 3 s at 50 Hz)."""
        return self.seconds_to_steps(self.commands.velocity.resampling_time)

    @property
    def push_interval_steps(self) -> int:
        """Push period in policy steps (150 for 3 s at 50 Hz)."""
        return self.seconds_to_steps(self.randomization.push_interval_s)

    def replace(self, **changes: object) -> EnvCfg:
        """Return a copy with ``changes`` applied (validated again)."""
        return dataclasses.replace(self, **changes)
