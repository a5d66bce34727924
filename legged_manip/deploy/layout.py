"""Dependency-free copies of the layouts a deployment needs: the policy state s_t and the two bridge payloads.

The training side owns ``POLICY_LAYOUT`` and the observation scales (``legged_manip.envs.observations``), but that
module imports torch and the task code, which a robot computer does not need. The copy here is plain Python;
``tests/deploy/test_layout.py`` checks that it equals the training side's, so the two cannot drift apart.

Joint blocks are in policy order (``legged_manip.robot``): legs FR, FL, RR, RL, then the arm, then the fingers.
"""

from __future__ import annotations

from collections.abc import Sequence

from legged_manip import robot

POLICY_BLOCKS: tuple[tuple[str, int], ...] = (
    ("base_roll_pitch", 2),
    ("base_ang_vel", 3),
    ("joint_pos", robot.NUM_JOINTS),
    ("joint_vel", robot.NUM_JOINTS),
    ("last_actions", robot.NUM_ACTUATED),
    ("foot_contacts", len(robot.LEGS)),
    ("vel_commands", 2),
    ("ee_goal_sphere", 3),
    ("ee_goal_orn_delta", 3),
)
"""The policy state s_t (75 values), as ``(name, width)`` in order; a copy of the env's ``POLICY_LAYOUT``."""

JOINT_VEL_SCALE = 0.05
"""Scale of the joint-velocity block of s_t (a copy of the env's ``JOINT_VEL_SCALE``)."""
ANG_VEL_SCALE = 1.0
"""Scale of the base angular-velocity block of s_t (a copy of the env's ``ANG_VEL_SCALE``)."""
OBS_CLAMP = 100.0
"""s_t is clamped to [-OBS_CLAMP, OBS_CLAMP] after non-finite values are zeroed (as the env does)."""
WAIST_INDEX = robot.ALL_JOINTS.index("widow_waist")
"""Index of the waist in a 20-wide joint block; its position offset is wrapped to [-pi, pi)."""

ROBOT_OBS_BLOCKS: tuple[tuple[str, int], ...] = (
    ("base_roll_pitch", 2),  # roll, pitch [rad]
    ("base_ang_vel", 3),  # base angular velocity in the base frame [rad/s], unscaled
    ("joint_pos", robot.NUM_JOINTS),  # absolute joint positions [rad or m], 20 joints in policy order
    ("joint_vel", robot.NUM_JOINTS),  # joint velocities [rad/s or m/s], unscaled
    ("foot_contacts", len(robot.LEGS)),  # 1.0 in contact, else 0.0, feet FR, FL, RR, RL
    ("vel_commands", 2),  # v_x [m/s], yaw rate [rad/s]
    ("ee_goal_sphere", 3),  # current EE goal (l, p, y) in the goal frame
)
"""What the robot sends each step (the payload of an OBSERVATION message): raw sensor readings and the commands,
54 float32 values. The policy side turns them into s_t (offsets, scales, its own last action)."""

ACTION_BLOCKS: tuple[tuple[str, int], ...] = (("joint_targets", robot.NUM_ACTUATED),)
"""What the policy sends back (the payload of an ACTION message): 18 PD joint targets [rad] in policy order."""


class BlockLayout:
    """Named, contiguous blocks of a flat vector (the plain-Python twin of the env's ``Layout``)."""

    def __init__(self, blocks: Sequence[tuple[str, int]]) -> None:
        """Build a layout from ``(name, width)`` pairs, in order.

        Raises:
            ValueError: on a repeated name or a non-positive width.
        """
        slices: dict[str, slice] = {}
        start = 0
        for name, width in blocks:
            if name in slices:
                raise ValueError(f"layout block {name!r} appears twice")
            if width <= 0:
                raise ValueError(f"layout block {name!r} has width {width}; it must be positive")
            slices[name] = slice(start, start + width)
            start += width
        self.blocks: tuple[tuple[str, int], ...] = tuple(blocks)
        """The ``(name, width)`` pairs, in order."""
        self.dim: int = start
        """Total width."""
        self._slices = slices

    @property
    def names(self) -> tuple[str, ...]:
        """Block names, in order."""
        return tuple(self._slices)

    def slice(self, name: str) -> slice:
        """The slice of block ``name``; the error lists the known blocks."""
        if name not in self._slices:
            raise KeyError(f"no block {name!r}; blocks are {list(self._slices)}")
        return self._slices[name]

    def width(self, name: str) -> int:
        """The width of block ``name``."""
        s = self.slice(name)
        return s.stop - s.start


POLICY_LAYOUT = BlockLayout(POLICY_BLOCKS)
"""s_t by name (75 values)."""
ROBOT_OBS_LAYOUT = BlockLayout(ROBOT_OBS_BLOCKS)
"""The OBSERVATION payload by name (54 values)."""
ACTION_LAYOUT = BlockLayout(ACTION_BLOCKS)
"""The ACTION payload by name (18 values)."""
