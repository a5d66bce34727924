"""The policy state s_t by name: its blocks, scales and clamp, in plain Python (no torch, no simulator).

One definition for both sides: the env assembles s_t from it (``legged_manip.envs.observations`` adds the torch
assembly), and the deploy runtime (``legged_manip.deploy``) rebuilds s_t on a robot computer from it. Joint blocks
are in the robot's policy order (:class:`legged_manip.robot.RobotDescription`): legs, then the arm, then the fingers.
"""

from __future__ import annotations

from collections.abc import Sequence

from legged_manip.robot import RobotDescription


def policy_blocks(robot: RobotDescription) -> tuple[tuple[str, int], ...]:
    """The policy state s_t as ``(name, width)`` in order: 75 values for the Go1 + WidowX (paper supplementary
    section 4; the reference code's 76 without v_y). Joint blocks have ``robot.num_joints`` entries (fingers
    included), in policy order; ``robot.wrapped_joint``'s position offset is wrapped to [-pi, pi)."""
    return (
        ("base_roll_pitch", 2),  # roll, pitch [rad]
        ("base_ang_vel", 3),  # base angular velocity in the base frame [rad/s] x ANG_VEL_SCALE
        ("joint_pos", robot.num_joints),  # q - q_default [rad or m], fingers included, wrapped joint wrapped
        ("joint_vel", robot.num_joints),  # q_dot x JOINT_VEL_SCALE
        ("last_actions", robot.num_actuated),  # the newest (undelayed, clipped) policy output
        ("foot_contacts", robot.num_legs),  # 1.0 in contact, else 0.0, feet in leg order
        ("vel_commands", 2),  # v_x [m/s], yaw rate [rad/s]
        ("ee_goal_sphere", 3),  # current EE goal (l, p, y) in the goal frame
        ("ee_goal_orn_delta", 3),  # EE orientation-goal delta (roll, pitch, yaw); always zero
    )


def privileged_blocks(robot: RobotDescription) -> tuple[tuple[str, int], ...]:
    """The privileged environment extrinsics e_t as ``(name, width)``: 24 values for the Go1 + WidowX (reference
    code's layout, joints in policy order)."""
    return (
        ("added_mass", 1),  # mass added to the base [kg]
        ("com_offset", 3),  # base centre-of-mass offset x, y, z [m]
        ("payload", 1),  # mass added at the end effector [kg]
        ("friction", 1),  # friction coefficient
        ("motor_strength", robot.num_actuated),  # motor strength - 1, actuated joints in policy order
    )


EE_ERROR_GROUP = "ee_error"
"""Name of the observation group holding the current EE goal less the EE in the goal frame (x, y, z; metres times
``EnvCfg.policy_ee_error_scale``), which the actor reads after s_t when the env gives it (``EnvCfg.policy_ee_error``;
not part of s_t)."""
EE_ERROR_DIM = 3
"""Width of the ``ee_error`` group."""
HEIGHT_SCAN_GROUP = "height_scan"
"""Name of the observation group holding the height scan for the actor (the base's height above the ground around
it, ``legged_manip.envs.observations.height_scan``, times ``EnvCfg.policy_height_scan_scale``), which the actor
reads after s_t (and after ``ee_error``) when the env gives it (``EnvCfg.policy_height_scan``; not part of s_t)."""
ACTOR_EXTRA_GROUPS = (EE_ERROR_GROUP, HEIGHT_SCAN_GROUP)
"""The groups an actor may read besides s_t, in the order it reads them (each behind its own env flag)."""
ACTOR_GROUP_FLAGS = {EE_ERROR_GROUP: "policy_ee_error", HEIGHT_SCAN_GROUP: "policy_height_scan"}
"""The ``EnvCfg`` field that turns each of :data:`ACTOR_EXTRA_GROUPS` on (``--env.policy-ee-error``, ...)."""
JOINT_VEL_SCALE = 0.05
"""Scale of the joint-velocity block of s_t (reference code: ``obs_scales.dof_vel`` 0.05)."""
ANG_VEL_SCALE = 1.0
"""Scale of the base angular-velocity block of s_t (reference code: ``obs_scales.ang_vel`` 1.0)."""
OBS_CLAMP = 100.0
"""s_t is clamped to [-OBS_CLAMP, OBS_CLAMP] after non-finite values are zeroed (reference code: ``clip_obs``)."""


class BlockLayout:
    """Named, contiguous blocks of a flat vector."""

    def __init__(self, blocks: Sequence[tuple[str, int]], what: str = "") -> None:
        """Build a layout from ``(name, width)`` pairs, in order; ``what`` names the vector in messages.

        Raises:
            ValueError: on a repeated name or a non-positive width.
        """
        self._what = f"{what} " if what else ""
        slices: dict[str, slice] = {}
        start = 0
        for name, width in blocks:
            if name in slices:
                raise ValueError(f"{self._what}layout block {name!r} appears twice")
            if width <= 0:
                raise ValueError(f"{self._what}layout block {name!r} has width {width}; it must be positive")
            slices[name] = slice(start, start + width)
            start += width
        self._slices = slices
        self.blocks: tuple[tuple[str, int], ...] = tuple(blocks)
        """The ``(name, width)`` pairs, in order."""
        self.dim: int = start
        """Total width."""

    @property
    def names(self) -> tuple[str, ...]:
        """Block names, in order."""
        return tuple(self._slices)

    def slice(self, name: str) -> slice:
        """The slice of block ``name`` in the flat vector.

        Raises:
            KeyError: naming the unknown block and listing the known ones.
        """
        if name not in self._slices:
            raise KeyError(f"no {self._what}block {name!r}; blocks are {list(self._slices)}")
        return self._slices[name]

    def width(self, name: str) -> int:
        """The width of block ``name``."""
        s = self.slice(name)
        return s.stop - s.start
