"""The layouts a deployment needs: the policy state s_t and the two bridge payloads, in plain Python.

The policy state's blocks, scales and clamp come from ``legged_manip.obs_layout``, the one definition the env
uses too (plain Python: no torch, no simulator); the bridge payloads are defined here.
Joint blocks are in policy order (``legged_manip.robot``): legs FR, FL, RR, RL, then the arm, then the fingers.
"""

from __future__ import annotations

from legged_manip import robot
from legged_manip.obs_layout import (  # noqa: F401  (re-exported for the runtime and the bridge)
    ANG_VEL_SCALE,
    JOINT_VEL_SCALE,
    OBS_CLAMP,
    POLICY_BLOCKS,
    WAIST_INDEX,
    BlockLayout,
)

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


POLICY_LAYOUT = BlockLayout(POLICY_BLOCKS)
"""s_t by name (75 values)."""
ROBOT_OBS_LAYOUT = BlockLayout(ROBOT_OBS_BLOCKS)
"""The OBSERVATION payload by name (54 values)."""
ACTION_LAYOUT = BlockLayout(ACTION_BLOCKS)
"""The ACTION payload by name (18 values)."""
