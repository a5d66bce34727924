"""Configuration of the whole-body task: control, commands, rewards, termination, randomization and resets.

Every config is a frozen, keyword-only dataclass whose fields declare their bounds (``Annotated[float, Range(...)]``,
markers of :mod:`confcheck`). :class:`EnvCfg` walks the whole tree at construction: a bad value raises
``ConfigError`` naming the flag a user types (for example ``--env.commands.ee.l-range``). Variants are built with
``dataclasses.replace`` in the task factories (``legged_manip/tasks``), never by mutation.

Sources of defaults: "paper" is the supplementary material of Fu, Cheng, Pathak (CoRL 2022); "reference code" is
the authors' public implementation (``MarkFzp/Deep-Whole-Body-Control``); "ours" marks a choice of this project.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Annotated, Any

import tyro

from confcheck import (
    Check,
    Choice,
    ConfigError,
    Pair,
    Range,
    flag,
    join,
    validate,
    validate_params,
)
from legged_manip.funcref import FuncRefError, TermFunc, resolve_func
from legged_manip.sim.config import SimCfg
from rsl_rl_ext.layout import STREAMS

ENV_PATH = "env"
"""Flag prefix of :class:`EnvCfg` on the training command line (``--env.*``)."""

STREAM_NAMES: tuple[str, ...] = STREAMS
"""The reward streams a term can add to: the learner's (``rsl_rl_ext.layout.STREAMS``, the one definition)."""
FIELD_EDGE_MARGIN = 1.0
"""An env whose base comes this close [m] to the edge of a heightfield ground ends its episode (a time-out: it
would walk off the field)."""


def _freeze_sequences(cfg: Any) -> None:
    """Turn list-valued fields into tuples so that a frozen config holds no mutable containers."""
    for f in dataclasses.fields(cfg):
        value = getattr(cfg, f.name)
        if isinstance(value, list):
            object.__setattr__(cfg, f.name, tuple(value))


_DURATION = Pair(0.0, 3600.0)
"""Bounds of a (min, max) duration pair [s]."""
_POSITIVE = Range(0.0, None, low_open=True)
"""A number > 0."""
_NON_NEGATIVE = Range(0.0, None)
"""A number >= 0."""
_DELTA = Range(0.0, 10.0)
"""Bounds of an action scale [rad per unit action]."""


@dataclass(kw_only=True, frozen=True)
class ControlCfg:
    """Action interface: joint target = default + action x delta range (x motor strength), delayed and clipped."""

    leg_delta_range: Annotated[tuple[float, ...], _DELTA] = ()
    """Leg action scale [rad per unit action], one per leg joint of the robot in policy order (checked by
    :class:`EnvCfg`), set by the task factory (widow_go1: 0.45 on each of the Go1's 12 joints, paper supplementary
    section 3). Empty: not set (the env refuses it)."""
    arm_delta_range: Annotated[tuple[float, ...], _DELTA] = ()
    """Arm action scale [rad per unit action], one per arm joint of the robot, set by the task factory (widow_go1:
    the WidowX's waist, shoulder, elbow, forearm_roll, wrist_angle, wrist_rotate, 2.1, 1, 1, 2.1, 1.7, 2.1, paper
    supplementary section 3). Empty: not set."""
    action_delay: Annotated[int, Range(0, 100, integer=True)] = 2
    """Policy steps between a policy output and the step it is applied in (reference code: 2, i.e. 40 ms)."""
    action_clip: Annotated[float, _POSITIVE] = 100.0
    """Actions are clipped to [-clip, clip] before use (reference code: 100, effectively unclipped)."""

    def __post_init__(self) -> None:
        """Store sequences as tuples (validated by :class:`EnvCfg`)."""
        _freeze_sequences(self)

    @property
    def action_scale(self) -> tuple[float, ...]:
        """The action scales [rad per unit action] in policy order: legs, then arm."""
        return self.leg_delta_range + self.arm_delta_range


@dataclass(kw_only=True, frozen=True)
class VelocityCommandCfg:
    """Base velocity command (v_x, yaw rate), resampled on a fixed period, with a dead band to standing."""

    lin_vel_x_range: Annotated[tuple[float, float], Pair(-10.0, 10.0)] = (0.0, 0.9)
    """Forward velocity command range [m/s] (reference code: [0, 0.9]; forward walking only)."""
    ang_vel_yaw_range: Annotated[tuple[float, float], Pair(-10.0, 10.0)] = (-1.0, 1.0)
    """Yaw-rate command range [rad/s] (reference code: [-1, 1])."""
    resampling_time: Annotated[float, _POSITIVE] = 3.0
    """Commands are resampled every this many seconds of episode time (reference code: 3 s)."""
    dead_band_lin_vel_x: Annotated[float, _NON_NEGATIVE] = 0.3
    """The whole command is zeroed unless v_x > this [m/s] or |yaw rate| > ``dead_band_ang_vel_yaw``
    (reference code: 0.3)."""
    dead_band_ang_vel_yaw: Annotated[float, _NON_NEGATIVE] = 0.6
    """Yaw-rate half of the dead band [rad/s] (reference code: 0.6)."""
    turn_in_place_share: Annotated[float, Range(0.0, 1.0)] = 0.0
    """Share of the drawn commands that turn on the spot: v_x = 0 and |yaw rate| ~ U(``dead_band_ang_vel_yaw``, the
    range's largest |yaw rate|), either sign (ours, off by default: the reference's uniform draw almost never asks
    for a pure turn; ``docs/fidelity.md``)."""
    turn_lin_vel_x_range: Annotated[tuple[float, float], Pair(0.0, 10.0)] = (0.0, 0.0)
    """v_x of the ``turn_in_place_share`` commands [m/s], drawn uniformly (ours; default (0, 0): on the spot). A range
    such as (0, 0.3) adds slow turns, between the walking turns the policy makes and the turn on the spot."""

    def __post_init__(self) -> None:
        """Store sequences as tuples (validated by :class:`EnvCfg`)."""
        _freeze_sequences(self)


@dataclass(kw_only=True, frozen=True)
class EEGoalCfg:
    """End-effector position goal: spherical (l, p, y) in the goal frame, lerped start to end, then held."""

    l_range: Annotated[tuple[float, float], Pair(0.0, 5.0)] = (0.2, 0.7)
    """Goal radius range [m] (reference code: [0.2, 0.7])."""
    p_range: Annotated[tuple[float, float], Pair(-math.pi / 2.0, math.pi / 2.0)] = (-2.0 * math.pi / 5.0, math.pi / 5.0)
    """Goal pitch (elevation, positive up) range [rad] (reference code: [-2 pi/5, pi/5])."""
    y_range: Annotated[tuple[float, float], Pair(-math.pi, math.pi)] = (-3.0 * math.pi / 5.0, 3.0 * math.pi / 5.0)
    """Goal yaw range [rad], positive to the left (reference code: [-3 pi/5, 3 pi/5])."""
    traj_time_range: Annotated[tuple[float, float], _DURATION, Range(0.0, 3600.0, low_open=True)] = (1.0, 3.0)
    """Per-env duration of the start-to-end interpolation [s], sampled once (reference code: [1, 3]); > 0, it
    divides a timer."""
    hold_time_range: Annotated[tuple[float, float], _DURATION] = (0.5, 2.0)
    """Per-env time the end goal is held before the next one [s], sampled once (reference code: [0.5, 2])."""
    frame_height: Annotated[float, Range(0.0, 10.0)] = 0.53
    """World height of the goal-frame origin [m] (paper supplementary section 3: 0.53)."""
    collision_lower: Annotated[tuple[float, float, float], Range(-10.0, 10.0)] = (-0.2, -0.15, -0.515)
    """Lower corner of the robot-body box in the goal frame [m]; goal paths through the box are rejected
    (reference code: [-0.2, -0.15, -0.35 - 0.165])."""
    collision_upper: Annotated[tuple[float, float, float], Range(-10.0, 10.0)] = (0.3, 0.15, -0.115)
    """Upper corner of the robot-body box in the goal frame [m] (reference code: [0.3, 0.15, 0.05 - 0.165])."""
    underground_limit: Annotated[float, Range(-10.0, 10.0)] = -0.57
    """Goal paths with a point below this goal-frame height [m] are rejected (reference code: -0.57)."""
    rejection_tries: Annotated[int, Range(1, 1000, integer=True)] = 10
    """Samples drawn per goal before keeping the last one even if its path collides (reference code: 10)."""
    rejection_points: Annotated[int, Range(2, 1000, integer=True)] = 10
    """Points checked along each start-to-end path, endpoints included (reference code: 10)."""
    init_start_sphere: Annotated[tuple[float, float, float], Range(-10.0, 10.0)] = (0.0, 0.0, 0.0)
    """Start (l, p, y) of the very first goal path, before any goal exists (reference code: zeros)."""
    low_goal_share: Annotated[float, Range(0.0, 1.0)] = 0.0
    """Share of the drawn goals that are low: l ~ U(``low_l_range``), p ~ U(``low_p_range``), y ~ U(``y_range``)
    (ours, off by default: under the reference's uniform draw about 2 % of the goals lie within 10 cm of the floor,
    where Table 3's ground points are; ``docs/fidelity.md``). The rejection rules apply to them as to any goal."""
    low_l_range: Annotated[tuple[float, float], Pair(0.0, 5.0)] = (0.5, 0.7)
    """Radius range of the low goals [m]."""
    low_p_range: Annotated[tuple[float, float], Pair(-math.pi / 2.0, math.pi / 2.0)] = (-2.0 * math.pi / 5.0, -0.95)
    """Pitch range of the low goals [rad] (at l = 0.6 m: 0.49-0.57 m below the goal frame, i.e. 4 cm to the floor
    with the frame at 0.53 m)."""
    world_fixed_share: Annotated[float, Range(0.0, 1.0)] = 0.0
    """Share of the envs (drawn at each reset) whose goal stays fixed in the world while their velocity command is
    zero: the goal frame freezes at the base pose where the zero command found it, and the goal is re-expressed in
    the moving goal frame every step, as ``evaluate pickup`` does with a goal on the ground (ours, off by default:
    in the reference the goal frame always follows the base, so a base that drifts while reaching costs nothing;
    ``docs/fidelity.md``)."""

    def __post_init__(self) -> None:
        """Store sequences as tuples (validated by :class:`EnvCfg`)."""
        _freeze_sequences(self)

    def cross_checks(self, path: str) -> None:
        """The collision box is non-empty: lower < upper on every axis."""
        for axis, (lo, hi) in enumerate(zip(self.collision_lower, self.collision_upper, strict=True)):
            if lo >= hi:
                raise ConfigError(f"{flag(join(join(path, 'collision_upper'), axis))}: {hi!r} must be > "
                                  f"collision_lower[{axis}] {lo!r} (the box must be non-empty)")


@dataclass(kw_only=True, frozen=True)
class CommandsCfg:
    """The two commands of the unified policy."""

    velocity: VelocityCommandCfg = field(default_factory=VelocityCommandCfg)
    """Base velocity command (locomotion)."""
    ee: EEGoalCfg = field(default_factory=EEGoalCfg)
    """End-effector position goal (manipulation)."""


def _resolvable(value: Any) -> str | None:
    """Why ``value`` names no function, or None."""
    try:
        resolve_func(value)
    except FuncRefError as err:
        return str(err)
    return None


@dataclass(kw_only=True, frozen=True)
class RewardTermCfg:
    """One reward term: weight x func(state, **params), added to one stream (a zero weight drops it)."""

    func: Annotated[tyro.conf.Suppress[TermFunc], Check(_resolvable)]
    """The term: a ``"package.module:function"`` reference (or the function), ``f(state, **params) -> (N,)``. Not a
    command-line flag; the other fields are (``--env.rewards.terms.<name>.weight 0.5``)."""
    weight: Annotated[float, Range(-1e6, 1e6)] = 0.0
    """Multiplier of the term (0: the term is not evaluated)."""
    stream: Annotated[str, Choice(*STREAM_NAMES)] = "loco"
    """The stream the term adds to: ``"manip"`` or ``"loco"``."""
    params: dict[str, Any] = field(default_factory=dict)
    """Keyword arguments of ``func`` (e.g. ``{"sigma": 1.0}``), checked against the bounds its keyword parameters
    declare (``sigma: Annotated[float, Range(...)]``)."""

    def cross_checks(self, path: str) -> None:
        """``params`` are exactly the keyword parameters of ``func``, each inside its declared bounds."""
        validate_params(resolve_func(self.func), self.params, join(path, "params"))


@dataclass(kw_only=True, frozen=True)
class RewardsCfg:
    """The reward terms of the two streams and how the streams are formed.

    Each stream is sum(weight x term) / ``divisor``, not multiplied by dt. A term is one entry of ``terms``
    (function, weight, stream, parameters); a zero weight drops it.
    """

    terms: dict[str, RewardTermCfg] = field(default_factory=dict)
    """Term name (the logging key) -> term, in the order of evaluation and of the logged terms. The schema has no
    terms of its own: a task factory fills them (``widow_go1``'s: :func:`legged_manip.tasks.widow_go1.reward_terms`,
    with their sources)."""
    divisor: Annotated[float, _POSITIVE] = 100.0
    """Each stream is divided by this (reference code: 100)."""
    positive_streams: Annotated[tuple[str, ...], Choice(*STREAM_NAMES)] = ("loco",)
    """Streams clipped at 0 per step, after the sum (ours, as legged_gym's ``only_positive_rewards``; reference
    code: none). With the reference weights, an untrained policy's energy penalty makes the per-step loco reward
    negative (Gaussian actions at the initial std, rough ground: energy -0.100 per step, the foot sensor -0.0001,
    surviving +0.002; the loco sum is positive on 12 % of steps), so ending an episode early pays; clipped,
    surviving never costs. Pass ``()`` for the literal reference streams (``docs/fidelity.md``)."""
    penalty_ramp_steps: Annotated[int, Range(0, 10**9, integer=True)] = 8000
    """Policy steps of the env over which every negative-weight term ramps in linearly from 0 to its weight (ours:
    200 iterations of the paper preset's 40 steps; 0 gives the reference code's full weights from the start). Under
    the initial exploration noise the energy term costs about 0.1 per step against a 0.002 survival bonus (``python
    -m legged_manip.diagnose``; the earlier support-force foot term cost another 0.3-1.6), which hides what
    surviving is worth. ``train --resume`` restores the count from the iteration."""

    def __post_init__(self) -> None:
        """Store sequences as tuples (validated by :class:`EnvCfg`)."""
        _freeze_sequences(self)

    def replace_term(self, name: str, **changes: Any) -> RewardsCfg:
        """A copy with the fields of term ``name`` changed (e.g. ``weight=0.0``)."""
        if name not in self.terms:
            raise ConfigError(f"rewards: no term {name!r}; terms: {list(self.terms)}")
        terms = {**self.terms, name: dataclasses.replace(self.terms[name], **changes)}
        return dataclasses.replace(self, terms=terms)


@dataclass(kw_only=True, frozen=True)
class TerminationCfg:
    """Early termination: the base too low, a counter-productive tilt, or the episode's time limit."""

    base_height: Annotated[float, Range(0.0, 10.0)] = 0.28
    """Terminate when the base is lower than this above the terrain under it [m] (paper supplementary
    section 3: 0.28)."""
    roll_limit: Annotated[float, Range(0.0, math.pi, low_open=True)] = 0.2
    """Roll beyond this [rad], away from the EE goal's side, terminates (paper supplementary section 3: 0.2)."""
    pitch_limit: Annotated[float, Range(0.0, math.pi, low_open=True)] = 0.2
    """Pitch beyond this [rad], away from the EE goal's elevation, terminates (paper supplementary section 3)."""
    episode_length_s: Annotated[float, _POSITIVE] = 20.0
    """Episode time limit [s] (paper supplementary section 3: 1000 steps at 50 Hz)."""
    tilt_reference: Annotated[str, Choice("ground", "world")] = "ground"
    """What roll and pitch are measured against for the tilt rule: ``"ground"``, the plane of the ground under the
    four feet (ours: on the paper's rough ground a robot standing still is tilted past 0.2 rad by the slope alone,
    measured 2026-12-16), or ``"world"``, the horizontal (paper; identical on flat ground)."""


@dataclass(kw_only=True, frozen=True)
class RandomizationCfg:
    """Domain randomization, sampled once per env at creation, and periodic pushes (reference code)."""

    randomize_friction: bool = True
    """Randomize the friction coefficient of the robot's contacts; off: the ground's nominal value."""
    friction_range: Annotated[tuple[float, float], Pair(0.0, 10.0)] = (0.25, 2.0)
    """Effective friction coefficient range (reference code's U[-0.5, 3] averaged with the ground's 1.0)."""
    randomize_added_mass: bool = True
    """Add a random mass to the base; off: 0."""
    added_mass_range: Annotated[tuple[float, float], Pair(-10.0, 100.0)] = (-0.5, 2.5)
    """Mass added to the base [kg] (reference code: [-0.5, 2.5])."""
    randomize_com_offset: bool = True
    """Shift the base's centre of mass; off: no shift."""
    com_offset_range: Annotated[tuple[float, float], Pair(-1.0, 1.0)] = (-0.15, 0.15)
    """Base centre-of-mass offset per axis x, y, z [m] (reference code: [-0.15, 0.15])."""
    randomize_payload: bool = True
    """Add a random payload at the end effector; off: 0."""
    payload_range: Annotated[tuple[float, float], Pair(0.0, 100.0)] = (0.0, 0.1)
    """Mass added to the end effector [kg] (reference code: [0, 0.1])."""
    randomize_motor_strength: bool = True
    """Scale each joint's action offset by a random motor strength; off: 1."""
    motor_strength_range: Annotated[tuple[float, float], Pair(0.0, 10.0)] = (0.7, 1.3)
    """Motor-strength factor of each of the 18 driven joints (reference code: [0.7, 1.3], legs and arm)."""
    motor_strength_per_reset: bool = False
    """Draw each env's motor strengths anew at every reset of it (ours, a deviation: the reference code draws them
    once per env for the whole run, which a few hundred CPU envs make a few hundred fixed draws); off: drawn once at
    creation. The privileged observation follows the new draw. Evaluations hold each world's draw fixed."""
    push_robots: bool = True
    """Periodically set the base's horizontal velocity to a random value."""
    push_interval_s: Annotated[float, _POSITIVE] = 3.0
    """Time between pushes [s] (reference code: 3)."""
    push_vel_range: Annotated[tuple[float, float], Pair(-10.0, 10.0)] = (-0.5, 0.5)
    """Base v_x and v_y set by a push [m/s], each axis (reference code: [-0.5, 0.5])."""
    push_standing_scale: Annotated[float, Range(0.0, 100.0)] = 2.5
    """Push velocity factor for envs whose velocity command is zero (reference code: 2.5)."""

    def __post_init__(self) -> None:
        """Store sequences as tuples (validated by :class:`EnvCfg`)."""
        _freeze_sequences(self)


@dataclass(kw_only=True, frozen=True)
class ResetCfg:
    """Initial state of an env at reset (reference code)."""

    joint_pos_scale_range: Annotated[tuple[float, float], Pair(0.0, 10.0)] = (0.8, 1.2)
    """Each joint starts at default x U[min, max] (reference code: [0.8, 1.2]; zero-default joints stay 0)."""
    root_vel_range: Annotated[tuple[float, float], Pair(-10.0, 10.0)] = (-0.1, 0.1)
    """Each of the 6 root velocity components starts at U[min, max] [m/s, rad/s] (reference code)."""
    xy_perturb_range: Annotated[tuple[float, float], Pair(-100.0, 100.0)] = (-0.5, 0.5)
    """The base starts at the env origin plus U[min, max] in x and in y [m] (reference code)."""
    ledge_distance_range: Annotated[tuple[float, float], Pair(0.0, 1000.0)] = (0.5, 1.25)
    """With ``sim.terrain.kind reference``: the env origin lies U[min, max] [m] before the ledge along x (reference
    code: x ~ U[-3.75, -3.0] for its ledge at -2.5), y anywhere on the field (at least 6 m from its y edges); with
    the xy perturbation a base starts 0-1.75 m before the ledge, on the rough strip, facing the flat ground."""
    max_footprint_spread: Annotated[float, _POSITIVE] = 0.03
    """Spawn spots are redrawn (up to ``spawn_tries`` times) while the ground under the base and the four feet
    spans more than this [m] (ours: dropped onto a steeper spot, a robot lands on one or two feet and can tip
    over before the policy acts). Walking, it still meets all of the terrain."""
    spawn_tries: Annotated[int, Range(1, 1000, integer=True)] = 10
    """Draws of a spawn spot per reset (the last one is kept)."""
    base_height: Annotated[float, Range(0.0, 10.0, low_open=True)] = 0.33
    """Initial base height [m] above the highest ground under the base and the four feet. Ours: the reference code
    drops the robot from 0.42 m, whose landing dips below the paper's 0.28 m height termination on this model;
    0.33 m is 1 cm above the nominal standing height (robot_facts B.1: 0.32 m)."""

    def __post_init__(self) -> None:
        """Store sequences as tuples (validated by :class:`EnvCfg`)."""
        _freeze_sequences(self)


@dataclass(kw_only=True, frozen=True)
class CurriculumCfg:
    """Terrain curriculum (ours, after legged_gym): every env walks on the row of the rough ground of its level
    (``sim.terrain.levels`` rows, flat to the paper's amplitude) and moves a row up or down after each episode by how
    far it walked against how far it was commanded to (``legged_manip.envs.curriculum``)."""

    enabled: bool = False
    """Spawn each env on the row of its level and update the levels at every episode end; needs rough ground with
    ``--env.sim.terrain.levels`` >= 2."""
    initial_max_level: Annotated[int, Range(0, 99, integer=True)] = 0
    """Levels start uniformly in [0, this] (0: every env starts on the flattest row)."""
    promote_ratio: Annotated[float, Range(0.0, 10.0)] = 0.5
    """An episode that lasted to its time limit and walked at least this fraction of its commanded forward distance
    moves its env one row up."""
    demote_ratio: Annotated[float, Range(0.0, 10.0)] = 0.25
    """An episode that walked less than this fraction of its commanded distance, or that ended by a fall, moves its
    env one row down."""
    min_commanded_distance: Annotated[float, Range(0.0, 1000.0)] = 1.0
    """Episodes commanded less forward distance than this [m] (mostly standing) keep their env's level, unless they
    ended by a fall."""

    def cross_checks(self, path: str) -> None:
        """Promotion needs more than demotion."""
        if self.demote_ratio > self.promote_ratio:
            raise ConfigError(f"{flag(join(path, 'demote_ratio'))}: {self.demote_ratio!r} must be <= promote_ratio "
                              f"{self.promote_ratio!r}")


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
    """Reward terms of both streams."""
    termination: TerminationCfg = field(default_factory=TerminationCfg)
    """Early termination and the time limit."""
    randomization: RandomizationCfg = field(default_factory=RandomizationCfg)
    """Domain randomization and pushes."""
    reset: ResetCfg = field(default_factory=ResetCfg)
    """Reset state distribution."""
    history_length: Annotated[int, Range(1, 1000, integer=True)] = 10
    """Frames of s_t kept for the adaptation module (paper Algorithm 1: s_{t-10:t-1})."""
    curriculum: CurriculumCfg = field(default_factory=CurriculumCfg)
    """Terrain curriculum (off by default)."""
    critic_base_velocity: bool = False
    """Append the base's linear velocity (base frame, 3 values [m/s]) to the critic's input, an asymmetric critic:
    the velocity-tracking reward is then a function of what the critic sees (legged_gym's critic observes it; the
    reference code's critic reads s_t and e_t only, and no part of s_t measures the base's velocity). The policy's
    input is unchanged, so a policy trained with it deploys as any other. Ours; off by default."""
    policy_ee_error: bool = False
    """Give the actor the EE's position error: the current goal less the EE, in the goal frame (base xy at the
    goal frame's fixed height, base yaw; 3 values, metres times ``policy_ee_error_scale``), as a fourth observation
    group ``ee_error`` that the actor reads after s_t (``agent.obs_groups['actor']`` gains it). s_t, the history phi
    reads and the critic are unchanged.
    The EE follows from the joint angles (forward kinematics), but the frame's height above the base does not: on a
    robot it needs the base height (from the legs' kinematics), so this is a deviation from the paper's s_t
    (``docs/fidelity.md``). Ours; off by default. ``--init-from`` a checkpoint without it widens the actor's first
    layer with zero weights for the new inputs, so the policy starts acting as the checkpoint's did."""
    policy_ee_error_scale: Annotated[float, Range(0.0, 1000.0, low_open=True)] = 10.0
    """Scale of the ``ee_error`` group (10: one unit per 10 cm). The errors that matter are a few centimetres, and
    zero-initialised weights on inputs of 0.01-0.1 grow slowly: at scale 1 the group's columns of the first layer
    reached a tenth to a fifth of the median column's norm after 300 iterations (``docs/results.md``, thirty-eighth
    lever)."""
    critic_height_scan: bool = False
    """Append a height scan to the critic's input (after the base velocity when both are on): the base's height
    above the ground at 35 points of a 0.9 m x 0.6 m grid around it in its yaw frame, less ``reset.base_height``
    (:func:`legged_manip.envs.observations.height_scan`). On rough ground the critic then knows the ground the
    returns depend on (legged_gym's critic and policy see such heights; the reference task's are blind). The
    policy stays blind and deploys as any other. Ours; off by default."""
    policy_height_scan: bool = False
    """Give the actor the height scan too (the critic's 35 points, :func:`legged_manip.envs.observations.height_scan`,
    times ``policy_height_scan_scale``), as an observation group ``height_scan`` that the actor reads after s_t and
    after ``ee_error`` (``agent.obs_groups['actor']`` gains it). s_t, the history phi reads and the critic are
    unchanged. A perceptive policy: the paper's is blind, and a robot needs a height map (a depth camera or a
    scanner) to run it, so this is a deviation (``docs/fidelity.md``). Ours; off by default. ``--init-from`` a
    checkpoint without it widens the actor's first layer with zero weights for the new inputs."""
    policy_height_scan_scale: Annotated[float, Range(0.0, 1000.0, low_open=True)] = 20.0
    """Scale of the actor's ``height_scan`` group (20: one unit per 5 cm). At legged_gym's 5 the zero-initialised
    columns a fine-tune inserts for the group moved too little to act in 200 iterations (a norm of 0.02 against
    s_t's 0.8; ``docs/results.md``, forty-fourth lever); at 20 the same weights act four times as much."""

    def __post_init__(self) -> None:
        """Validate the whole tree (flags ``--env.*``)."""
        validate(self, ENV_PATH)

    def cross_checks(self, path: str) -> None:
        """One action scale per leg and per arm joint of the robot; a curriculum has rows to move between; on the
        reference field the robots start on its rough strip."""
        terrain = self.sim.terrain
        if self.curriculum.enabled and (terrain.kind != "rough" or terrain.levels < 2):
            raise ConfigError(f"{flag(join(join(path, 'curriculum'), 'enabled'))}: needs rough ground with at least "
                              f"2 rows (--env.sim.terrain.kind rough --env.sim.terrain.levels N, N >= 2); got "
                              f"kind {terrain.kind!r}, levels {terrain.levels}")
        if self.curriculum.enabled and self.curriculum.initial_max_level >= terrain.levels:
            raise ConfigError(f"{flag(join(join(path, 'curriculum'), 'initial_max_level'))}: "
                              f"{self.curriculum.initial_max_level} must be < --env.sim.terrain.levels "
                              f"{terrain.levels}")
        farthest = self.reset.ledge_distance_range[1] + max(abs(v) for v in self.reset.xy_perturb_range)
        room = terrain.strip_length - FIELD_EDGE_MARGIN
        if terrain.kind == "reference" and farthest > room:
            raise ConfigError(f"{flag(join(join(path, 'reset'), 'ledge_distance_range'))}: "
                              f"{self.reset.ledge_distance_range!r} plus the xy perturbation puts bases up to "
                              f"{farthest:g} m behind the ledge, more than the {room:g} m of rough strip there "
                              f"(--env.sim.terrain.strip-length {terrain.strip_length:g} less the "
                              f"{FIELD_EDGE_MARGIN:g} m margin to the field's back edge)")
        r = self.sim.description
        control = join(path, "control")
        for name, joints in (("leg_delta_range", r.num_leg_joints), ("arm_delta_range", r.num_arm_joints)):
            n = len(getattr(self.control, name))
            if n and n != joints:  # empty: not set yet (a task factory sets it; the env refuses an empty one)
                raise ConfigError(f"{flag(join(control, name))}: {n} values; robot {r.name!r} has {joints} "
                                  f"{name.split('_')[0]} joints, one value each")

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

    def replace(self, **changes: object) -> EnvCfg:
        """Return a copy with ``changes`` applied (validated again)."""
        return dataclasses.replace(self, **changes)
