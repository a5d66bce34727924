"""Reward terms of the two streams (manipulation, locomotion), their sum, and per-episode logging.

Each term is a pure function ``f(state, **params) -> (N,)`` of a :class:`RewardState` and its own keyword
parameters, whose bounds it declares (``sigma: Annotated[float, Range(...)]``). A term is used through one config
entry, ``RewardsCfg.terms[name] = RewardTermCfg(func, weight, stream, params)`` (defaults in
:func:`legged_manip.tasks.widow_go1.reward_terms`), so a term can be tested alone and grep finds its definition.
Each stream is sum(weight x term) / divisor, with no dt factor (reference code).

Adding a term: write its function here, add its entry to a task factory's table (``reward_terms``).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Annotated, Any

import torch

from confcheck import Range
from legged_manip.envs.commands import SPHERE_L, SPHERE_P, SPHERE_Y, VEL_CMD_LIN_X, VEL_CMD_YAW
from legged_manip.envs.config import STREAM_NAMES, RewardsCfg
from legged_manip.funcref import resolve_func
from legged_manip.math_utils import sphere_to_cart
from legged_manip.robot import RobotDescription

STREAMS: tuple[str, ...] = STREAM_NAMES  # rsl_rl_ext.layout.STREAMS
"""Reward streams, in the order of the columns of the stream tensor (and of ``extras["reward_streams"]``)."""
MANIP = STREAMS.index("manip")
"""Column of the manipulation stream."""
LOCO = STREAMS.index("loco")
"""Column of the locomotion stream."""


def _evenly_spaced_slice(indices: tuple[int, ...]) -> slice:
    """The slice selecting exactly ``indices`` (which must be evenly spaced)."""
    step = indices[1] - indices[0]
    result = slice(indices[0], indices[-1] + 1, step)
    if tuple(range(result.start, result.stop, step)) != indices:
        raise RuntimeError(f"indices {indices} are not evenly spaced")
    return result


@dataclass(frozen=True)
class JointSlices:
    """Where a robot's joint groups sit in a policy-order vector of the actuated joints."""

    legs: slice
    """The leg joints."""
    arm: slice
    """The arm joints."""
    hips: slice
    """The hip (abduction) joints, one per leg (a slice: indexing by a list would copy it to the device)."""


def joint_slices(robot: RobotDescription) -> JointSlices:
    """The joint groups of ``robot`` as slices; raises RuntimeError if its hips are not evenly spaced."""
    return JointSlices(legs=robot.leg_slice, arm=robot.arm_slice, hips=_evenly_spaced_slice(robot.hip_indices))

_AXIS_X, _AXIS_Y, _AXIS_Z = 0, 1, 2
"""Axis columns of a 3-vector."""


GROUND_CONTACT_FORCE = 0.01
"""Contact force [N] above which a trunk or leg body counts as on the ground: :func:`body_ground_contact`'s count, and
``evaluate commands``' ``body_ground_share``."""


@dataclass(kw_only=True)
class RewardState:
    """Everything the reward terms read, for N envs, on one device. Joint vectors are in policy order."""

    base_lin_vel_b: torch.Tensor
    """Base linear velocity in the base frame (N, 3) [m/s]."""
    base_ang_vel_b: torch.Tensor
    """Base angular velocity in the base frame (N, 3) [rad/s]."""
    vel_commands: torch.Tensor
    """Velocity commands (N, 2): v_x [m/s], yaw rate [rad/s]."""
    torques: torch.Tensor
    """Joint torques of the last physics substep (N, 18) [N·m]."""
    joint_vel: torch.Tensor
    """Joint velocities after the last substep (N, 18) [rad/s]."""
    actions: torch.Tensor
    """The (delayed) actions applied this step (N, 18), unscaled."""
    policy_actions: torch.Tensor
    """The policy's (undelayed, clipped) actions of this step (N, 18), unscaled."""
    previous_policy_actions: torch.Tensor
    """The policy's actions of the step before (N, 18); zero on an episode's first step."""
    foot_force_z: torch.Tensor
    """Support (contact) force z of each foot in its local frame (N, 4) [N], feet FR, FL, RR, RL."""
    foot_sensor_z: torch.Tensor
    """Emulated foot force sensor z, local frame (N, 4) [N]: the net force on the foot (foot mass x acceleration),
    about 0 for a resting foot, large at impacts (``WidowGo1Sim.foot_sensor_forces``)."""
    foot_air_time_landed: torch.Tensor
    """(N, 4) [s]: for a foot that touched down this step (support contact after none), how long it was in the air;
    0 for every other foot (feet FR, FL, RR, RL)."""
    foot_contact: torch.Tensor
    """(N, 4) bool: support contact of each foot after this step (``WidowGo1Sim.foot_contact``), feet FR, FL, RR,
    RL."""
    ee_sphere: torch.Tensor
    """End-effector position in goal-frame spherical coordinates (N, 3): l [m], p [rad], y [rad]."""
    ee_goal_sphere: torch.Tensor
    """Current (interpolated) EE goal in the same coordinates (N, 3)."""
    joints: JointSlices
    """The robot's joint groups inside the joint vectors above (:func:`joint_slices`)."""
    arm_self_contact: torch.Tensor | None = None
    """(N,) bool: in the last physics step an arm link touched the trunk or a leg with a contact force (the pick-up
    evaluation's self-collision); None when no term reads it (the env measures it only for :func:`arm_self_contact`
    with a non-zero weight)."""
    foot_clearance: torch.Tensor | None = None
    """(N, 4) [m]: each foot sphere's lowest point above the ground under its centre (feet FR, FL, RR, RL); None
    where a caller builds the state without the ground (the env always fills it)."""
    body_ground_contact: torch.Tensor | None = None
    """(N,) float: how many trunk and leg bodies (a calf's box, a knee, the trunk; not the foot spheres) pressed on
    the ground in the last physics step; None when no term reads it (the env measures it only for
    :func:`body_ground_contact` with a non-zero weight)."""
    goal_anchor_travel: torch.Tensor | None = None
    """(N,) [m]: how far the base has moved over the ground (xy) since its goal frame froze, for the envs whose EE
    goal is held in the world under a zero command (``commands.ee.world_fixed_share``); 0 for the others, whose
    anchor follows the base. None when no goal is held in the world (a share of 0)."""


def _measured(state: RewardState, name: str) -> torch.Tensor:
    """The optional field ``name`` of ``state`` (one the env measures only for the term that reads it), as the state's
    float dtype.

    Raises:
        ValueError: naming the field when the state carries None there.
    """
    value = getattr(state, name)
    if value is None:
        raise ValueError(f"this reward term needs RewardState.{name} (the env measures it when the term has a "
                         "non-zero weight)")
    return value.to(state.base_lin_vel_b.dtype)


RewardFunc = Callable[..., torch.Tensor]
"""A reward term: ``f(state, **params) -> (N,)``."""


# ---------------------------------------------------------------------------------------------------------------------
# Locomotion terms
# ---------------------------------------------------------------------------------------------------------------------


def tracking_lin_vel_x_l1(state: RewardState, *,
                          zero_command_scale: Annotated[float, Range(0.0, 10.0)] = 1.0) -> torch.Tensor:
    """|v_x^cmd| - |v_x^cmd - v_x|: at most |v_x^cmd|, reached on perfect tracking; 0 when standing still. Under a
    zero v_x command (standing, or a pure turn) the term is -|v_x|, the cost of drifting, times
    ``zero_command_scale`` (1: the reference code's term; below 1 lets a turn on the spot drift for less)."""
    cmd = state.vel_commands[:, VEL_CMD_LIN_X]
    term = cmd.abs() - (cmd - state.base_lin_vel_b[:, _AXIS_X]).abs()
    if zero_command_scale == 1.0:
        return term
    return torch.where(cmd == 0.0, zero_command_scale * term, term)


def tracking_ang_vel_yaw_exp(state: RewardState, *,
                             sigma: Annotated[float, Range(0.0, None, low_open=True)]) -> torch.Tensor:
    """exp(-|w^cmd - w_z| / sigma), in (0, 1]; ``sigma`` [rad/s] scales the exponent."""
    error = (state.vel_commands[:, VEL_CMD_YAW] - state.base_ang_vel_b[:, _AXIS_Z]).abs()
    return torch.exp(-error / sigma)


def tracking_ang_vel_yaw_l1(state: RewardState) -> torch.Tensor:
    """|w^cmd| - |w^cmd - w_z|, the yaw rate's analogue of :func:`tracking_lin_vel_x_l1`: at most |w^cmd|, reached
    on perfect tracking, and a constant slope towards it however far the turn is from the command (the exponential
    kernel's slope vanishes far from it); -|w_z| under a zero yaw command. Ours, not in the reference code."""
    cmd = state.vel_commands[:, VEL_CMD_YAW]
    return cmd.abs() - (cmd - state.base_ang_vel_b[:, _AXIS_Z]).abs()


def survive(state: RewardState) -> torch.Tensor:
    """1 per step."""
    return torch.ones_like(state.base_lin_vel_b[:, _AXIS_X])


def energy_square(state: RewardState) -> torch.Tensor:
    """Sum over the 12 leg joints of the squared mechanical power (tau q_dot)^2 [W^2]."""
    legs = state.joints.legs
    power = state.torques[:, legs] * state.joint_vel[:, legs]
    return power.square().sum(dim=-1)


def hip_action_l2(state: RewardState) -> torch.Tensor:
    """Sum of the squared applied actions of the four hip (abduction) joints."""
    return state.actions[:, state.joints.hips].square().sum(dim=-1)


def foot_contacts_z(state: RewardState) -> torch.Tensor:
    """Sum over the four feet of the squared foot-frame force-sensor reading z [N^2] (the reference's term: its
    sensors read the net force on the foot, so this penalizes impacts and foot accelerations, not support)."""
    return state.foot_sensor_z.square().sum(dim=-1)


def foot_support_z(state: RewardState) -> torch.Tensor:
    """Sum over the four feet of the squared foot-frame support (contact) force z [N^2]: a standing robot pays for
    carrying its weight (about 4 x 35^2 N^2). Not the reference's term; selectable for comparison."""
    return state.foot_force_z.square().sum(dim=-1)


def feet_air_time(state: RewardState, *, target: Annotated[float, Range(0.0, 10.0)]) -> torch.Tensor:
    """Sum over the feet that touched down this step of (air time - ``target`` [s]), while a command asks the base to
    move: steps longer than ``target`` pay, shorter ones cost, standing pays 0 (legged_gym's ``feet_air_time``; not
    in the reference code). 0 under a zero (dead-band) command."""
    landed = state.foot_air_time_landed
    stepped = (landed - target) * (landed > 0.0).to(landed.dtype)
    moving = (state.vel_commands != 0.0).any(dim=-1).to(landed.dtype)
    return stepped.sum(dim=-1) * moving


def feet_clearance(state: RewardState, *, target: Annotated[float, Range(0.0, 1.0, low_open=True)]) -> torch.Tensor:
    """Sum over the feet in the air of min(clearance, ``target``) / ``target`` while a command asks the base to move,
    in [0, 4]; 0 under a zero (dead-band) command (ours, not in the reference code). A positive weight pays for
    swinging the feet high enough to clear the bumps of rough ground, where a blind stride's toes and shins catch.

    Raises:
        ValueError: when the state carries no clearances (``foot_clearance`` is None).
    """
    clearance = _measured(state, "foot_clearance")
    lifted = clearance.clamp(0.0, target) / target * (~state.foot_contact).to(clearance.dtype)
    moving = (state.vel_commands != 0.0).any(dim=-1).to(lifted.dtype)
    return lifted.sum(dim=-1) * moving


def stance_under_command(state: RewardState) -> torch.Tensor:
    """1 while every foot has support contact under an active command (the robot stands where it was asked to move
    or turn), else 0; 0 under a zero (dead-band) command. Ours, not in the reference code: a negative weight makes
    standing still cost against stepping, the first move of a turn on the spot."""
    all_down = state.foot_contact.all(dim=-1)
    moving = (state.vel_commands != 0.0).any(dim=-1)
    return (all_down & moving).to(state.base_lin_vel_b.dtype)


def standing_drift(state: RewardState) -> torch.Tensor:
    """|v_xy| [m/s], the base's speed over the ground, under a zero (dead-band) command; 0 while a command is active.
    Ours, not in the reference code, whose only drift cost is -|v_x| from the v_x term (sideways walking is free): a
    negative weight makes the robot hold its place while it reaches, as the pick-up trials' goals fixed in the world
    ask."""
    standing = (state.vel_commands == 0.0).all(dim=-1).to(state.base_lin_vel_b.dtype)
    return torch.linalg.vector_norm(state.base_lin_vel_b[:, _AXIS_X:_AXIS_Y + 1], dim=-1) * standing


def standing_travel(state: RewardState, *, cap: Annotated[float, Range(0.0, 100.0, low_open=True)] = 0.5
                    ) -> torch.Tensor:
    """min(d, ``cap``) [m] under a zero (dead-band) command, d the base's distance over the ground from where its
    goal frame froze (``RewardState.goal_anchor_travel``); 0 while a command is active. Ours, not in the reference
    code. :func:`standing_drift` charges the speed, which a slow walk to a goal held in the world keeps low; this
    charges the displacement, every step until the base is back, meant to hold the robot where the goal was set, as
    a pick-up trial asks. ``cap`` bounds the cost of a robot that has walked far. Measured (``docs/results.md``,
    forty-seventh and forty-eighth levers): in the loco stream, clipped at 0 per step, a large weight saturates and
    the base walks off; in the manipulation stream it does not hold the base better than the drift cost alone.

    Raises:
        ValueError: when the state carries no travel (no goal held in the world).
    """
    standing = (state.vel_commands == 0.0).all(dim=-1).to(state.base_lin_vel_b.dtype)
    return _measured(state, "goal_anchor_travel").clamp(max=cap) * standing


def body_ground_contact(state: RewardState) -> torch.Tensor:
    """How many trunk and leg bodies other than the feet press on the ground (legged_gym's ``collision`` term on the
    calves and thighs, scale 0 in the reference task; ours adds the hips and the trunk). A negative weight pays for a
    stride that keeps the shins off the bumps of rough ground, what ``evaluate commands`` reports as
    ``body_ground_share``.

    Raises:
        ValueError: when the state carries no contact counts (``body_ground_contact`` is None).
    """
    return _measured(state, "body_ground_contact")


def leg_action_rate(state: RewardState) -> torch.Tensor:
    """Sum over the 12 leg joints of the squared change of the policy's action since the last step (legged_gym's
    ``action_rate``, on the legs)."""
    legs = state.joints.legs
    return (state.policy_actions[:, legs] - state.previous_policy_actions[:, legs]).square().sum(dim=-1)


# ---------------------------------------------------------------------------------------------------------------------
# Manipulation terms
# ---------------------------------------------------------------------------------------------------------------------


SphereWeights = Annotated[tuple[float, float, float], Range(0.0, 1e6)]
"""Weights of the (l [1/m], p [1/rad], y [1/rad]) errors of the EE tracking exponent."""


def ee_sphere_error(state: RewardState, weights: tuple[float, float, float]) -> torch.Tensor:
    """Weighted spherical L1 error sum_k w_k |ee_k - goal_k| (N,); the yaw difference is not wrapped."""
    error = (state.ee_sphere - state.ee_goal_sphere).abs()
    w_l, w_p, w_y = weights
    return w_l * error[:, SPHERE_L] + w_p * error[:, SPHERE_P] + w_y * error[:, SPHERE_Y]


def tracking_ee_sphere(state: RewardState, *, weights: SphereWeights) -> torch.Tensor:
    """exp(-weighted spherical L1 EE error), in (0, 1]; ``weights`` of the (l, p, y) errors."""
    return torch.exp(-ee_sphere_error(state, weights))


def tracking_ee_cartesian_exp(state: RewardState, *,
                              sigma: Annotated[float, Range(0.0, None, low_open=True)]) -> torch.Tensor:
    """exp(-|x_ee - x_goal| / sigma), in (0, 1], on the Cartesian distance [m] between the EE and its current goal
    (ours, not in the reference code). Beside :func:`tracking_ee_sphere`, whose exponent changes by only 0.53 per
    radian of pitch and 0.27 per radian of yaw (at l = 0.6 m, 0.1 rad is 6 cm), a ``sigma`` of a few centimetres
    pays for the last centimetres to the goal."""
    return torch.exp(-ee_position_error(state) / sigma)


def arm_self_contact(state: RewardState) -> torch.Tensor:
    """1 while an arm link touches the trunk or a leg (the self-collision the pick-up trials count), else 0 (ours, not
    in the reference code, whose arm is free to strike the body). A negative weight teaches the arm to reach the
    floor past the front legs instead of through them.

    Raises:
        ValueError: when the state carries no contact flags (``arm_self_contact`` is None).
    """
    return _measured(state, "arm_self_contact")


def arm_energy_abs_sum(state: RewardState) -> torch.Tensor:
    """Sum over the 6 arm joints of the absolute mechanical power |tau q_dot| [W]."""
    arm = state.joints.arm
    return (state.torques[:, arm] * state.joint_vel[:, arm]).abs().sum(dim=-1)


# ---------------------------------------------------------------------------------------------------------------------
# Registration and sum
# ---------------------------------------------------------------------------------------------------------------------


@dataclass(frozen=True, kw_only=True)
class RewardTerm:
    """One weighted reward term of one stream, as evaluated (built from a config entry)."""

    name: str
    """Term name (its key in ``RewardsCfg.terms`` and the logging key)."""
    func: RewardFunc
    """The term, ``f(state, **params) -> (N,)``."""
    weight: float
    """Multiplier of the term."""
    stream: str
    """``"manip"`` or ``"loco"``."""
    params: Mapping[str, Any] = field(default_factory=dict)
    """Keyword arguments of ``func``."""

    def __call__(self, state: RewardState) -> torch.Tensor:
        """The unweighted term (N,)."""
        return self.func(state, **self.params)


def build_reward_terms(cfg: RewardsCfg) -> tuple[RewardTerm, ...]:
    """The terms of ``cfg`` with a non-zero weight, in config order."""
    return tuple(
        RewardTerm(name=name, func=resolve_func(term.func), weight=float(term.weight), stream=term.stream,
                   params=dict(term.params))
        for name, term in cfg.terms.items()
        if term.weight != 0.0
    )


def penalty_scale(step: int, ramp_steps: int) -> float:
    """Factor on the negative-weight terms after ``step`` policy steps: min(step / ramp_steps, 1); 1 without a ramp."""
    if ramp_steps <= 0:
        return 1.0
    return min(max(step, 0) / ramp_steps, 1.0)


def compute_rewards(state: RewardState, terms: Sequence[RewardTerm], divisor: float,
                    positive_streams: Sequence[str] = (),
                    penalty_factor: float = 1.0) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
    """Evaluate every term and sum them into the two streams.

    Args:
        state: The tensors the terms read.
        terms: Terms from :func:`build_reward_terms`.
        divisor: Each stream is divided by this (``cfg.divisor``).
        positive_streams: Streams clipped at 0 after the sum (``cfg.positive_streams``).
        penalty_factor: Multiplies the terms with a negative weight (see :func:`penalty_scale`).

    Returns:
        ``(streams, contributions)``: streams (N, 2) in :data:`STREAMS` order, each sum(weight x term) / divisor;
        contributions maps each term name to its (N,) share of its stream, weight x term / divisor (before the
        clipping of a stream, so the terms show what the policy did).
    """
    n = state.base_lin_vel_b.shape[0]
    streams = torch.zeros(n, len(STREAMS), dtype=state.base_lin_vel_b.dtype, device=state.base_lin_vel_b.device)
    contributions: dict[str, torch.Tensor] = {}
    for term in terms:
        weight = term.weight * penalty_factor if term.weight < 0.0 else term.weight
        value = term(state) * (weight / divisor)
        contributions[term.name] = value
        streams[:, STREAMS.index(term.stream)] += value
    for stream in positive_streams:
        column = STREAMS.index(stream)
        streams[:, column] = streams[:, column].clamp(min=0.0)
    return streams, contributions


# ---------------------------------------------------------------------------------------------------------------------
# Metrics and episode logging
# ---------------------------------------------------------------------------------------------------------------------


def velocity_error(state: RewardState) -> torch.Tensor:
    """Per-step L1 velocity-tracking error |v_x^cmd - v_x| + |w^cmd - w_z| (N,) (paper Figure 2's Vel Error)."""
    return (state.vel_commands[:, VEL_CMD_LIN_X] - state.base_lin_vel_b[:, _AXIS_X]).abs() + (
        state.vel_commands[:, VEL_CMD_YAW] - state.base_ang_vel_b[:, _AXIS_Z]
    ).abs()


def leg_action_change(state: RewardState) -> torch.Tensor:
    """Per-step smoothness of the legs: mean over the leg joints of |a_t - a_{t-1}| of the policy's actions (N,)."""
    legs = state.joints.legs
    return (state.policy_actions[:, legs] - state.previous_policy_actions[:, legs]).abs().mean(dim=-1)


def ee_position_error(state: RewardState) -> torch.Tensor:
    """Per-step Cartesian distance between the EE and its current goal (N,) [m] (paper Figure 2's EE Error)."""
    return torch.linalg.vector_norm(sphere_to_cart(state.ee_sphere) - sphere_to_cart(state.ee_goal_sphere), dim=-1)


class RewardLogger:
    """Per-env episode sums of every term and of the paper's Figure 2 metrics, and their means over the episodes
    that finished since the last :meth:`summary`.

    Keys of :meth:`episode_values` and :meth:`summary` (each summary value a 0-dim tensor, the mean over the
    episodes that finished; 0 when none did):

    - ``Episode_Reward/<stream>/<term>``: episode sum of the term's contribution (weight x term / divisor);
    - ``Episode_Reward/<stream>/total``: episode sum of the stream;
    - ``Metrics/episode_vel_error``: episode sum of |v_x^cmd - v_x| + |w^cmd - w_z|;
    - ``Metrics/episode_ee_error``: episode sum of the Cartesian EE error [m];
    - ``Metrics/ee_error_cm``: the EE error averaged over the episode's steps [cm];
    - ``Metrics/leg_action_change``: :func:`leg_action_change` averaged over the episode's steps;
    - ``Metrics/episode_steps``: episode length [policy steps];
    - any per-env values passed to :meth:`end_episodes` (e.g. ``Termination/<cause>``);
    - ``Metrics/num_episodes`` (summary only): how many episodes finished.

    Nothing syncs with the host: sums and counts stay on the device.
    """

    def __init__(self, terms: Sequence[RewardTerm], num_envs: int, device: torch.device | str) -> None:
        """Allocate zeroed sums for ``terms`` and the metrics."""
        self.term_names: tuple[str, ...] = tuple(t.name for t in terms)
        self.term_streams: tuple[str, ...] = tuple(t.stream for t in terms)
        self.num_envs = num_envs
        self.device = device
        self.term_sums = torch.zeros(num_envs, len(terms), device=device)
        """(N, K) episode sums of each term's contribution."""
        self.stream_sums = torch.zeros(num_envs, len(STREAMS), device=device)
        """(N, 2) episode sums of each stream."""
        self.vel_error_sum = torch.zeros(num_envs, device=device)
        """(N,) episode sums of the velocity error."""
        self.ee_error_sum = torch.zeros(num_envs, device=device)
        """(N,) episode sums of the Cartesian EE error [m]."""
        self.action_change_sum = torch.zeros(num_envs, device=device)
        """(N,) episode sums of the leg-action change per step."""
        self.steps = torch.zeros(num_envs, device=device)
        """(N,) steps accumulated this episode."""
        self.episode_sums: dict[str, torch.Tensor] = {
            k: torch.zeros(num_envs, device=device) for k in ("vel_error", "ee_error", "action_change", "steps")}
        """(N,) sums over each env's episode up to the last :meth:`end_episodes`, taken before the finished envs
        were zeroed: the velocity error, the Cartesian EE error [m], the leg-action change and the step count (for
        scripted evaluation)."""
        self._totals: dict[str, torch.Tensor] = {}
        self._count = torch.zeros((), device=device)

    def add(self, state: RewardState, streams: torch.Tensor, contributions: Mapping[str, torch.Tensor]) -> None:
        """Accumulate one step of every env (call after :func:`compute_rewards`, before resets)."""
        if self.term_names:
            self.term_sums += torch.stack([contributions[name] for name in self.term_names], dim=-1)
        self.stream_sums += streams
        self.vel_error_sum += velocity_error(state)
        self.ee_error_sum += ee_position_error(state)
        self.action_change_sum += leg_action_change(state)
        self.steps += 1.0

    def episode_values(self) -> dict[str, torch.Tensor]:
        """Each env's episode values so far: logging key (see the class docstring) -> (N,)."""
        values = {f"Episode_Reward/{stream}/{name}": self.term_sums[:, k]
                  for k, (name, stream) in enumerate(zip(self.term_names, self.term_streams, strict=True))}
        values.update({f"Episode_Reward/{stream}/total": self.stream_sums[:, s] for s, stream in enumerate(STREAMS)})
        values["Metrics/episode_vel_error"] = self.vel_error_sum
        values["Metrics/episode_ee_error"] = self.ee_error_sum
        values["Metrics/ee_error_cm"] = 100.0 * self.ee_error_sum / self.steps.clamp(min=1.0)
        values["Metrics/leg_action_change"] = self.action_change_sum / self.steps.clamp(min=1.0)
        values["Metrics/episode_steps"] = self.steps
        return values

    def end_episodes(self, done_mask: torch.Tensor, extra: Mapping[str, torch.Tensor] | None = None) -> None:
        """Add the episodes of the envs in ``done_mask`` (N,) bool to the summary, then zero those envs.

        Args:
            done_mask: The envs whose episode ended this step.
            extra: More per-env values (N,) to average over the finished episodes, e.g. ``Termination/<cause>``.
        """
        done = done_mask.to(self.steps.dtype)  # (N,)
        values = self.episode_values()
        for key, value in (extra or {}).items():
            values[key] = value.to(self.steps.dtype)
        if not self._totals:
            self._totals = {k: torch.zeros((), device=self.device) for k in values}
        for key, value in values.items():
            self._totals[key] += (value * done).sum()
        self._count += done.sum()
        self.episode_sums = {"vel_error": self.vel_error_sum.clone(), "ee_error": self.ee_error_sum.clone(),
                             "action_change": self.action_change_sum.clone(), "steps": self.steps.clone()}

        # Zero the finished envs
        self.term_sums.masked_fill_(done_mask.unsqueeze(-1), 0.0)
        self.stream_sums.masked_fill_(done_mask.unsqueeze(-1), 0.0)
        for buf in (self.vel_error_sum, self.ee_error_sum, self.action_change_sum, self.steps):
            buf.masked_fill_(done_mask, 0.0)

    def summary(self) -> dict[str, torch.Tensor]:
        """Means over the episodes finished since the last summary (keys: the class docstring), and their count
        ``Metrics/num_episodes``; starts the next summary from zero."""
        count = self._count.clamp(min=1.0)
        out = {key: total / count for key, total in self._totals.items()}
        out["Metrics/num_episodes"] = self._count.clone()
        for total in self._totals.values():
            total.zero_()
        self._count.zero_()
        return out
