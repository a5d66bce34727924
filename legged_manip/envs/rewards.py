"""Reward terms of the two streams (manipulation, locomotion), their sum, and per-episode logging.

Each term is a pure function of a :class:`RewardState` and the :class:`RewardsCfg`, returning (N,). Terms are
registered as data (:class:`RewardTerm`: name, function, weight, stream), so a term can be tested alone and
grep finds its definition. Each stream is sum(weight x term) / divisor, with no dt factor (reference code).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import torch

from legged_manip import robot
from legged_manip.envs.commands import SPHERE_L, SPHERE_P, SPHERE_Y, VEL_CMD_LIN_X, VEL_CMD_YAW
from legged_manip.envs.config import REWARD_WEIGHT_FIELDS, RewardsCfg
from legged_manip.envs.math_utils import sphere_to_cart

STREAMS: tuple[str, ...] = ("manip", "loco")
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


HIP_SLICE = _evenly_spaced_slice(robot.HIP_INDICES)
"""The four hip joints in a policy-order vector, as a slice (indexing by a list would copy it to the device)."""

_AXIS_X, _AXIS_Z = 0, 2
"""Axis columns of a 3-vector."""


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
    foot_force_z: torch.Tensor
    """Contact force z of each foot in its local frame (N, 4) [N], feet FR, FL, RR, RL."""
    ee_sphere: torch.Tensor
    """End-effector position in goal-frame spherical coordinates (N, 3): l [m], p [rad], y [rad]."""
    ee_goal_sphere: torch.Tensor
    """Current (interpolated) EE goal in the same coordinates (N, 3)."""


RewardFunc = Callable[[RewardState, RewardsCfg], torch.Tensor]
"""A reward term: ``f(state, cfg) -> (N,)``."""


# ---------------------------------------------------------------------------------------------------------------------
# Locomotion terms
# ---------------------------------------------------------------------------------------------------------------------


def tracking_lin_vel_x_l1(state: RewardState, cfg: RewardsCfg) -> torch.Tensor:
    """|v_x^cmd| - |v_x^cmd - v_x|: at most |v_x^cmd|, reached on perfect tracking; 0 when standing still."""
    cmd = state.vel_commands[:, VEL_CMD_LIN_X]
    return cmd.abs() - (cmd - state.base_lin_vel_b[:, _AXIS_X]).abs()


def tracking_ang_vel_yaw_exp(state: RewardState, cfg: RewardsCfg) -> torch.Tensor:
    """exp(-|w^cmd - w_z| / sigma), in (0, 1]."""
    error = (state.vel_commands[:, VEL_CMD_YAW] - state.base_ang_vel_b[:, _AXIS_Z]).abs()
    return torch.exp(-error / cfg.yaw_tracking_sigma)


def survive(state: RewardState, cfg: RewardsCfg) -> torch.Tensor:
    """1 per step."""
    return torch.ones_like(state.base_lin_vel_b[:, _AXIS_X])


def energy_square(state: RewardState, cfg: RewardsCfg) -> torch.Tensor:
    """Sum over the 12 leg joints of the squared mechanical power (tau q_dot)^2 [W^2]."""
    power = state.torques[:, robot.LEG_SLICE] * state.joint_vel[:, robot.LEG_SLICE]
    return power.square().sum(dim=-1)


def hip_action_l2(state: RewardState, cfg: RewardsCfg) -> torch.Tensor:
    """Sum of the squared applied actions of the four hip (abduction) joints."""
    return state.actions[:, HIP_SLICE].square().sum(dim=-1)


def foot_contacts_z(state: RewardState, cfg: RewardsCfg) -> torch.Tensor:
    """Sum over the four feet of the squared foot-frame contact force z [N^2]."""
    return state.foot_force_z.square().sum(dim=-1)


# ---------------------------------------------------------------------------------------------------------------------
# Manipulation terms
# ---------------------------------------------------------------------------------------------------------------------


def ee_sphere_error(state: RewardState, cfg: RewardsCfg) -> torch.Tensor:
    """Weighted spherical L1 error sum_k w_k |ee_k - goal_k| (N,); the yaw difference is not wrapped."""
    error = (state.ee_sphere - state.ee_goal_sphere).abs()
    w_l, w_p, w_y = cfg.sphere_error_weights
    return w_l * error[:, SPHERE_L] + w_p * error[:, SPHERE_P] + w_y * error[:, SPHERE_Y]


def tracking_ee_sphere(state: RewardState, cfg: RewardsCfg) -> torch.Tensor:
    """exp(-weighted spherical L1 EE error), in (0, 1]."""
    return torch.exp(-ee_sphere_error(state, cfg))


def arm_energy_abs_sum(state: RewardState, cfg: RewardsCfg) -> torch.Tensor:
    """Sum over the 6 arm joints of the absolute mechanical power |tau q_dot| [W]."""
    return (state.torques[:, robot.ARM_SLICE] * state.joint_vel[:, robot.ARM_SLICE]).abs().sum(dim=-1)


# ---------------------------------------------------------------------------------------------------------------------
# Registration and sum
# ---------------------------------------------------------------------------------------------------------------------


@dataclass(frozen=True, kw_only=True)
class RewardTerm:
    """One weighted reward term of one stream."""

    name: str
    """Term name (also the weight's field in :class:`RewardsCfg` and the logging key)."""
    func: RewardFunc
    """The term, ``f(state, cfg) -> (N,)``."""
    weight: float
    """Multiplier of the term."""
    stream: str
    """``"manip"`` or ``"loco"``."""


TERM_REGISTRY: Mapping[str, tuple[RewardFunc, str]] = {
    "tracking_ee_sphere": (tracking_ee_sphere, "manip"),
    "arm_energy_abs_sum": (arm_energy_abs_sum, "manip"),
    "tracking_lin_vel_x_l1": (tracking_lin_vel_x_l1, "loco"),
    "tracking_ang_vel_yaw_exp": (tracking_ang_vel_yaw_exp, "loco"),
    "survive": (survive, "loco"),
    "energy_square": (energy_square, "loco"),
    "hip_action_l2": (hip_action_l2, "loco"),
    "foot_contacts_z": (foot_contacts_z, "loco"),
}
"""Every available term: name -> (function, stream). Each name is a weight field of :class:`RewardsCfg`."""

if set(TERM_REGISTRY) != set(REWARD_WEIGHT_FIELDS):  # pragma: no cover - a programming error caught at import
    raise RuntimeError(f"reward terms {sorted(TERM_REGISTRY)} do not match RewardsCfg {sorted(REWARD_WEIGHT_FIELDS)}")


def build_reward_terms(cfg: RewardsCfg) -> tuple[RewardTerm, ...]:
    """The terms with a non-zero weight in ``cfg``, in registry order (manip terms first)."""
    terms = []
    for name, (func, stream) in TERM_REGISTRY.items():
        weight = getattr(cfg, name)
        if weight != 0.0:
            terms.append(RewardTerm(name=name, func=func, weight=float(weight), stream=stream))
    return tuple(terms)


def penalty_scale(step: int, ramp_steps: int) -> float:
    """Factor on the negative-weight terms after ``step`` policy steps: min(step / ramp_steps, 1); 1 without a ramp."""
    if ramp_steps <= 0:
        return 1.0
    return min(max(step, 0) / ramp_steps, 1.0)


def compute_rewards(state: RewardState, terms: Sequence[RewardTerm], divisor: float,
                    cfg: RewardsCfg, penalty_factor: float = 1.0) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
    """Evaluate every term and sum them into the two streams.

    Args:
        state: The tensors the terms read.
        terms: Terms from :func:`build_reward_terms`.
        divisor: Each stream is divided by this (``cfg.divisor``).
        cfg: Reward settings, passed to every term (term parameters such as sigma and the sphere error weights);
            the streams named in ``cfg.positive_streams`` are clipped at 0 after the sum.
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
        value = term.func(state, cfg) * (weight / divisor)
        contributions[term.name] = value
        streams[:, STREAMS.index(term.stream)] += value
    for stream in cfg.positive_streams:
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


def ee_position_error(state: RewardState) -> torch.Tensor:
    """Per-step Cartesian distance between the EE and its current goal (N,) [m] (paper Figure 2's EE Error)."""
    return torch.linalg.vector_norm(sphere_to_cart(state.ee_sphere) - sphere_to_cart(state.ee_goal_sphere), dim=-1)


class RewardLogger:
    """Per-env episode sums of every term and of the paper's Figure 2 metrics, reported when episodes end.

    Keys returned by :meth:`pop` (each a 0-dim tensor, the mean over the envs that finished):

    - ``Episode_Reward/<stream>/<term>``: episode sum of the term's contribution (weight x term / divisor);
    - ``Episode_Reward/<stream>/total``: episode sum of the stream;
    - ``Metrics/episode_vel_error``: episode sum of |v_x^cmd - v_x| + |w^cmd - w_z|;
    - ``Metrics/episode_ee_error``: episode sum of the Cartesian EE error [m];
    - ``Metrics/ee_error_cm``: the EE error averaged over the episode's steps [cm];
    - ``Metrics/episode_steps``: episode length [policy steps];
    - ``Metrics/num_finished``: how many envs finished (the means are 0 when none did).
    """

    def __init__(self, terms: Sequence[RewardTerm], num_envs: int, device: torch.device | str) -> None:
        """Allocate zeroed sums for ``terms`` and the metrics."""
        self.term_names: tuple[str, ...] = tuple(t.name for t in terms)
        self.term_streams: tuple[str, ...] = tuple(t.stream for t in terms)
        self.num_envs = num_envs
        self.term_sums = torch.zeros(num_envs, len(terms), device=device)
        """(N, K) episode sums of each term's contribution."""
        self.stream_sums = torch.zeros(num_envs, len(STREAMS), device=device)
        """(N, 2) episode sums of each stream."""
        self.vel_error_sum = torch.zeros(num_envs, device=device)
        """(N,) episode sums of the velocity error."""
        self.ee_error_sum = torch.zeros(num_envs, device=device)
        """(N,) episode sums of the Cartesian EE error [m]."""
        self.steps = torch.zeros(num_envs, device=device)
        """(N,) steps accumulated this episode."""

    def add(self, state: RewardState, streams: torch.Tensor, contributions: Mapping[str, torch.Tensor]) -> None:
        """Accumulate one step of every env (call after :func:`compute_rewards`, before resets)."""
        if self.term_names:
            self.term_sums += torch.stack([contributions[name] for name in self.term_names], dim=-1)
        self.stream_sums += streams
        self.vel_error_sum += velocity_error(state)
        self.ee_error_sum += ee_position_error(state)
        self.steps += 1.0

    def pop(self, done_mask: torch.Tensor) -> dict[str, torch.Tensor]:
        """Means over the envs in ``done_mask`` (N,) bool of their episode values; then zero those envs.

        Returns:
            Logging keys (see the class docstring) -> 0-dim tensors on the logger's device (no host sync).
        """
        done = done_mask.to(self.steps.dtype)  # (N,)
        count = done.sum()
        denom = count.clamp(min=1.0)

        def mean(values: torch.Tensor) -> torch.Tensor:
            """Mean over the finished envs of (N,) values."""
            return (values * done).sum() / denom

        out: dict[str, torch.Tensor] = {}
        for k, (name, stream) in enumerate(zip(self.term_names, self.term_streams, strict=True)):
            out[f"Episode_Reward/{stream}/{name}"] = mean(self.term_sums[:, k])
        for s, stream in enumerate(STREAMS):
            out[f"Episode_Reward/{stream}/total"] = mean(self.stream_sums[:, s])
        out["Metrics/episode_vel_error"] = mean(self.vel_error_sum)
        out["Metrics/episode_ee_error"] = mean(self.ee_error_sum)
        out["Metrics/ee_error_cm"] = mean(100.0 * self.ee_error_sum / self.steps.clamp(min=1.0))
        out["Metrics/episode_steps"] = mean(self.steps)
        out["Metrics/num_finished"] = count

        # Zero the finished envs
        self.term_sums.masked_fill_(done_mask.unsqueeze(-1), 0.0)
        self.stream_sums.masked_fill_(done_mask.unsqueeze(-1), 0.0)
        for buf in (self.vel_error_sum, self.ee_error_sum, self.steps):
            buf.masked_fill_(done_mask, 0.0)
        return out
