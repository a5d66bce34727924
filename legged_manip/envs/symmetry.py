"""The left-right mirror of the task: observations and actions reflected through the base's xz-plane.

The robot is (nearly) symmetric about that plane, so the policy's action for a mirrored state should be the mirrored
action. The learner can ask for that with a mirror loss (``--agent.algorithm.mirror-loss-coef``, ours; the reference
has none): a policy that learns to turn one way then turns the other way too. Every block of every observation group
has a mirror rule here, by name; a block without one raises, so a new block cannot be mirrored wrongly by default.

Each mirror is a signed permutation ``y[..., i] = sign[i] x[..., index[i]]`` (:class:`SignedPermutation`): joints
swap with their partner (FR <-> FL, RR <-> RL, the fingers), angles about x or z change sign, y components of vectors
change sign, as do roll and yaw; pitch, x and z stay.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import torch
from tensordict import TensorDict

from legged_manip.envs.observations import EE_ERROR_GROUP, HEIGHT_SCAN_GROUP, Layout, height_scan_mirror
from legged_manip.robot import RobotDescription


@dataclass(frozen=True)
class SignedPermutation:
    """``y[..., i] = sign[i] * x[..., index[i]]`` over the last axis."""

    index: torch.Tensor
    """(D,) long: where each output entry comes from."""
    sign: torch.Tensor
    """(D,) float: +1 or -1 per output entry."""

    @staticmethod
    def of(pairs: Sequence[tuple[int, float]], device: torch.device | str = "cpu") -> SignedPermutation:
        """From ``(source index, sign)`` pairs, one per output entry; raises ValueError unless a permutation."""
        index = [int(i) for i, _ in pairs]
        if sorted(index) != list(range(len(index))):
            raise ValueError(f"a mirror must permute its entries; got sources {index}")
        return SignedPermutation(torch.tensor(index, dtype=torch.long, device=device),
                                 torch.tensor([float(s) for _, s in pairs], device=device))

    @property
    def dim(self) -> int:
        """Width of the vectors it maps."""
        return int(self.index.numel())

    def __call__(self, x: torch.Tensor) -> torch.Tensor:
        """The mirrored ``x`` (..., D), a new tensor."""
        if x.shape[-1] != self.dim:
            raise ValueError(f"mirror of width {self.dim} applied to a tensor of shape {tuple(x.shape)}")
        return x[..., self.index] * self.sign.to(x.dtype)

    def to(self, device: torch.device | str) -> SignedPermutation:
        """The same permutation on ``device``."""
        return SignedPermutation(self.index.to(device), self.sign.to(device))


def _signs(*signs: float) -> tuple[tuple[int, float], ...]:
    """A block that keeps its entries in place, with these signs."""
    return tuple((i, s) for i, s in enumerate(signs))


EE_ERROR_MIRROR = _signs(1.0, -1.0, 1.0)
"""Mirror of the ``ee_error`` group: x, y, z in the goal frame, which sits on the mirror plane."""


def block_rules(robot: RobotDescription) -> dict[str, tuple[tuple[int, float], ...]]:
    """The mirror of every named observation block, as ``(source, sign)`` pairs local to the block.

    Blocks of :func:`legged_manip.obs_layout.policy_blocks`, :func:`~legged_manip.obs_layout.privileged_blocks` and
    the critic's extra inputs (``base_lin_vel``, ``height_scan``).
    """
    joints = robot.joint_mirror()
    actuated = joints[: robot.num_actuated]
    legs = tuple((j, 1.0) for j in robot.leg_mirror)
    return {
        # s_t
        "base_roll_pitch": _signs(-1.0, 1.0),
        "base_ang_vel": _signs(-1.0, 1.0, -1.0),
        "joint_pos": joints,
        "joint_vel": joints,
        "last_actions": actuated,
        "foot_contacts": legs,
        "vel_commands": _signs(1.0, -1.0),  # v_x, yaw rate
        "ee_goal_sphere": _signs(1.0, 1.0, -1.0),  # l, p, y: the goal frame sits on the mirror plane
        "ee_goal_orn_delta": _signs(-1.0, 1.0, -1.0),  # roll, pitch, yaw
        # e_t
        "added_mass": _signs(1.0),
        "com_offset": _signs(1.0, -1.0, 1.0),
        "payload": _signs(1.0),
        "friction": _signs(1.0),
        "motor_strength": tuple((j, 1.0) for j, _ in actuated),  # a gain per joint: it moves with its joint
        # the critic's extra inputs
        "base_lin_vel": _signs(1.0, -1.0, 1.0),
        "height_scan": height_scan_mirror(),  # point (x, y) takes (x, -y)
    }


def layout_mirror(blocks: Sequence[tuple[str, int]], rules: Mapping[str, Sequence[tuple[int, float]]],
                  device: torch.device | str = "cpu") -> SignedPermutation:
    """The mirror of a flat vector of named ``blocks`` (``(name, width)`` in order) from per-block ``rules``.

    Raises:
        ValueError: naming a block without a rule, or one whose rule has the wrong width.
    """
    pairs: list[tuple[int, float]] = []
    start = 0
    for name, width in blocks:
        if name not in rules:
            raise ValueError(f"observation block {name!r} has no mirror rule (legged_manip.envs.symmetry.block_rules)")
        rule = rules[name]
        if len(rule) != width:
            raise ValueError(f"mirror rule of block {name!r} has {len(rule)} entries, the block {width}")
        pairs += [(start + i, s) for i, s in rule]
        start += width
    return SignedPermutation.of(pairs, device)


class TaskMirror:
    """The mirror of the env's observation groups and of its actions (what the learner's mirror loss calls).

    Args:
        robot: The robot (it must declare its mirror, :meth:`RobotDescription.joint_mirror`).
        policy: The layout of s_t (also each frame of the history).
        privileged: The layout of e_t.
        critic_blocks: The critic input's blocks in order: s_t's, e_t's, then the extra ones
            (:meth:`legged_manip.envs.widow_go1_env.WidowGo1Env.critic_blocks`).
        default_joint_pos: The pose joint offsets are taken from (20,); it must be its own mirror, else the
            mirrored offsets would not be offsets of the mirrored pose.
        device: Where the permutations live.
    """

    def __init__(self, robot: RobotDescription, policy: Layout, privileged: Layout,
                 critic_blocks: Sequence[tuple[str, int]], default_joint_pos: torch.Tensor,
                 device: torch.device | str = "cpu") -> None:
        """Build the permutations; raises ValueError when the default pose is not mirror-symmetric."""
        rules = block_rules(robot)
        self.policy = layout_mirror(policy.blocks, rules, device)
        """Mirror of s_t (and of every history frame)."""
        self.privileged = layout_mirror(privileged.blocks, rules, device)
        """Mirror of e_t."""
        self.critic = layout_mirror(critic_blocks, rules, device)
        """Mirror of the critic's input."""
        self.ee_error = SignedPermutation.of(EE_ERROR_MIRROR, device)
        """Mirror of the ``ee_error`` group (a goal-frame vector: y changes sign)."""
        self.height_scan = SignedPermutation.of(height_scan_mirror(), device)
        """Mirror of the actor's ``height_scan`` group (point (x, y) takes (x, -y))."""
        self.actions_mirror = SignedPermutation.of(robot.joint_mirror()[: robot.num_actuated], device)
        """Mirror of an action vector (policy order)."""
        joints = SignedPermutation.of(robot.joint_mirror(), device)
        default = default_joint_pos.to(device)
        if not torch.allclose(joints(default), default, atol=1e-6):
            raise ValueError(f"the default joint pose {default.tolist()} is not its own mirror "
                             f"({joints(default).tolist()}); joint offsets cannot be mirrored")

    def observations(self, obs: TensorDict) -> TensorDict:
        """Every group of ``obs`` mirrored (``policy``, ``privileged``, ``history`` frame by frame, ``critic``,
        ``ee_error``, ``height_scan``); raises KeyError on a group it does not know."""
        maps = {"policy": self.policy, "privileged": self.privileged, "history": self.policy, "critic": self.critic,
                EE_ERROR_GROUP: self.ee_error, HEIGHT_SCAN_GROUP: self.height_scan}
        groups = list(obs.keys())
        unknown = sorted(set(groups) - set(maps))
        if unknown:
            raise KeyError(f"no mirror for observation group(s) {unknown}; known: {sorted(maps)}")
        return TensorDict({key: maps[key](obs[key]) for key in groups}, batch_size=obs.batch_size, device=obs.device)

    def actions(self, actions: torch.Tensor) -> torch.Tensor:
        """Mirrored actions (..., 18)."""
        return self.actions_mirror(actions)
