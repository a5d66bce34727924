"""The layouts a deployment needs: the policy state s_t and the two bridge payloads, of one robot, in plain Python.

The policy state's blocks, scales and clamp come from ``legged_manip.obs_layout``, the one definition the env
uses too (plain Python: no torch, no simulator); the bridge payloads are defined here. Every width derives from a
:class:`~legged_manip.robot.RobotDescription` passed in; joint blocks are in its policy order (legs, then the arm,
then the fingers). :func:`deploy_layouts` bundles the three.
"""

from __future__ import annotations

from dataclasses import dataclass

from legged_manip.obs_layout import (  # noqa: F401  (re-exported for the runtime and the bridge)
    ACTOR_EXTRA_GROUPS,
    ACTOR_GROUP_FLAGS,
    ANG_VEL_SCALE,
    JOINT_VEL_SCALE,
    OBS_CLAMP,
    BlockLayout,
    policy_blocks,
)
from legged_manip.robot import RobotDescription


def robot_obs_blocks(robot: RobotDescription) -> tuple[tuple[str, int], ...]:
    """What the robot sends each step (the payload of an OBSERVATION message) as ``(name, width)`` in order.

    Raw sensor readings and the commands, 54 float32 values for the Go1 + WidowX; the policy side turns them into
    s_t (offsets, scales, its own last action). Joint blocks have ``robot.num_joints`` entries, fingers included.
    """
    return (
        ("base_roll_pitch", 2),  # roll, pitch [rad]
        ("base_ang_vel", 3),  # base angular velocity in the base frame [rad/s], unscaled
        ("joint_pos", robot.num_joints),  # absolute joint positions [rad or m], all joints in policy order
        ("joint_vel", robot.num_joints),  # joint velocities [rad/s or m/s], unscaled
        ("foot_contacts", robot.num_legs),  # 1.0 in contact, else 0.0, feet in leg order
        ("vel_commands", 2),  # v_x [m/s], yaw rate [rad/s]
        ("ee_goal_sphere", 3),  # current EE goal (l, p, y) in the goal frame
    )


def action_blocks(robot: RobotDescription) -> tuple[tuple[str, int], ...]:
    """What the policy sends back (the payload of an ACTION message) as ``(name, width)``: one PD joint target
    [rad] per actuated joint in policy order (18 for the Go1 + WidowX)."""
    return (("joint_targets", robot.num_actuated),)


@dataclass(frozen=True, eq=False)
class DeployLayouts:
    """The three layouts of one robot's deployment (build with :func:`deploy_layouts`)."""

    robot: RobotDescription
    """The robot they describe."""
    policy: BlockLayout
    """s_t by name (``obs_layout.policy_blocks``; 75 values for the Go1 + WidowX)."""
    robot_obs: BlockLayout
    """The OBSERVATION payload by name (:func:`robot_obs_blocks`; 54 values)."""
    action: BlockLayout
    """The ACTION payload by name (:func:`action_blocks`; 18 values)."""


_CACHE: dict[int, DeployLayouts] = {}
"""Layouts by ``id`` of their robot; each entry keeps its robot alive, so an id is never reused while cached."""
_CACHE_SIZE = 32


def deploy_layouts(robot: RobotDescription) -> DeployLayouts:
    """The policy-state, robot-observation and action layouts of ``robot`` (built once per description object).

    Raises:
        TypeError: when ``robot`` is not a :class:`~legged_manip.robot.RobotDescription` (e.g. a name: resolve it
            with ``legged_manip.robot.get_robot`` first).
    """
    if not isinstance(robot, RobotDescription):
        raise TypeError(f"robot: expected a RobotDescription, got {type(robot).__name__} {robot!r} "
                        "(resolve a name with legged_manip.robot.get_robot)")
    cached = _CACHE.get(id(robot))
    if cached is not None and cached.robot is robot:
        return cached
    layouts = DeployLayouts(
        robot=robot,
        policy=BlockLayout(policy_blocks(robot), what="policy state"),
        robot_obs=BlockLayout(robot_obs_blocks(robot), what="robot observation"),
        action=BlockLayout(action_blocks(robot), what="action"),
    )
    if len(_CACHE) >= _CACHE_SIZE:
        del _CACHE[next(iter(_CACHE))]
    _CACHE[id(robot)] = layouts
    return layouts
