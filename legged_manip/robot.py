"""Named facts about the Go1 + WidowX 250s robot: joint and body names, orders, defaults and gains.

Every index used elsewhere in the code derives from the tuples here; there are no magic indices.
Sources: ``robot_facts.md`` (kinematics) and the paper's supplementary material (gains, default pose).
"""

from __future__ import annotations

from legged_manip import RESOURCES_DIR

URDF_PATH = RESOURCES_DIR / "robots" / "widow_go1" / "widow_go1.urdf"
"""The robot description authored for this project."""

LEGS: tuple[str, ...] = ("FR", "FL", "RR", "RL")
"""Leg order of the policy (and of the real robot): front-right, front-left, rear-right, rear-left."""

LEG_JOINT_KINDS: tuple[str, ...] = ("hip", "thigh", "calf")

LEG_JOINTS: tuple[str, ...] = tuple(f"{leg}_{kind}_joint" for leg in LEGS for kind in LEG_JOINT_KINDS)
"""The 12 leg joints in policy order: FR (hip, thigh, calf), FL, RR, RL."""

ARM_JOINTS: tuple[str, ...] = (
    "widow_waist",
    "widow_shoulder",
    "widow_elbow",
    "widow_forearm_roll",
    "widow_wrist_angle",
    "widow_wrist_rotate",
)
"""The 6 arm joints in policy order."""

FINGER_JOINTS: tuple[str, ...] = ("widow_left_finger", "widow_right_finger")
"""The two prismatic finger joints (not driven by the policy; held by a stiff PD)."""

ACTUATED_JOINTS: tuple[str, ...] = LEG_JOINTS + ARM_JOINTS
"""The 18 joints the policy drives, in policy order (legs, then arm)."""

ALL_JOINTS: tuple[str, ...] = ACTUATED_JOINTS + FINGER_JOINTS
"""All 20 joints in policy order: the 18 actuated joints, then the fingers (the observation's joint blocks)."""

NUM_LEG_JOINTS = len(LEG_JOINTS)
NUM_ARM_JOINTS = len(ARM_JOINTS)
NUM_ACTUATED = len(ACTUATED_JOINTS)
NUM_JOINTS = len(ALL_JOINTS)

LEG_SLICE = slice(0, NUM_LEG_JOINTS)
"""Leg joints inside any vector in policy order."""
ARM_SLICE = slice(NUM_LEG_JOINTS, NUM_ACTUATED)
"""Arm joints inside any vector in policy order."""
FINGER_SLICE = slice(NUM_ACTUATED, NUM_JOINTS)
"""Finger joints inside a 20-wide vector in policy order."""

HIP_INDICES: tuple[int, ...] = tuple(i for i, name in enumerate(LEG_JOINTS) if "_hip_" in name)
"""Policy-order indices of the four hip (abduction) joints."""

BASE_BODY = "trunk"
"""The floating-base body."""
FOOT_BODIES: tuple[str, ...] = tuple(f"{leg}_foot" for leg in LEGS)
"""Foot bodies in policy leg order."""
CALF_BODIES: tuple[str, ...] = tuple(f"{leg}_calf" for leg in LEGS)
"""Calf bodies in policy leg order (a foot is welded to its calf)."""
EE_BODY = "ee_gripper_link"
"""The end-effector frame."""
GRIPPER_BODY = "gripper_link"
"""The body the end effector is welded to (wrist_rotate's child)."""

FOOT_OFFSET_IN_CALF = (0.0, 0.0, -0.213)
"""Foot centre in its calf frame [m] (robot_facts B.1, ``*_foot_fixed``)."""
EE_OFFSET_IN_GRIPPER = (0.093575, 0.0, 0.0)
"""``ee_gripper_link`` origin in the ``gripper_link`` frame [m] (robot_facts A.4)."""
NOMINAL_FEET_XY: tuple[tuple[float, float], ...] = ((0.1725, -0.1574), (0.1725, 0.1574), (-0.2037, -0.1574),
                                                   (-0.2037, 0.1574))
"""Foot centres in the trunk frame at the default pose [m], x and y, legs FR, FL, RR, RL (robot_facts B.1)."""
FOOT_RADIUS = 0.02
"""Foot collision sphere radius [m] (robot_facts B.1)."""

ARM_MOUNT_XYZ = (0.03, 0.0, 0.057)
"""Arm base pose in the trunk frame [m] (robot_facts C.1)."""

ARM_BASE_MASS = 0.538736
"""Mass of the arm's base link [kg] (robot_facts A.2); welded to the trunk, so merged into it in simulation."""
ARM_BASE_COM_IN_TRUNK = (0.03 - 0.0380446, 0.000613892, 0.057 + 0.0193354)
"""COM of the arm's base link in the trunk frame [m]: mount (C.1) plus its link-frame COM (A.2)."""

DEFAULT_LEG_POS: tuple[float, ...] = (-0.1, 0.8, -1.5, 0.1, 0.8, -1.5, -0.1, 0.8, -1.5, 0.1, 0.8, -1.5)
"""Default leg joint targets [rad], FR, FL, RR, RL (paper supplementary, section 3)."""
DEFAULT_ARM_POS: tuple[float, ...] = (0.0,) * NUM_ARM_JOINTS
"""Default arm joint targets [rad] (paper supplementary, section 3)."""
DEFAULT_ACTUATED_POS: tuple[float, ...] = DEFAULT_LEG_POS + DEFAULT_ARM_POS

FINGER_OPEN = 0.037
"""Finger slide position when fully open [m] (left finger; the right one is mirrored)."""
FINGER_CLOSED = 0.015
"""Finger slide position when closed [m] (left finger)."""

LEG_KP, LEG_KD = 50.0, 1.0
"""Leg PD gains [N·m/rad], [N·m·s/rad] (paper supplementary, section 3)."""
ARM_KP, ARM_KD = 5.0, 0.5
"""Arm PD gains [N·m/rad], [N·m·s/rad] (paper supplementary, section 3)."""
FINGER_KP, FINGER_KD = 200.0, 5.0
"""Stiff PD that holds the fingers at their commanded opening [N/m], [N·s/m]."""

EFFORT_LIMITS: dict[str, float] = {
    **{
        f"{leg}_{kind}_joint": eff
        for leg in LEGS
        for kind, eff in zip(LEG_JOINT_KINDS, (23.7, 23.7, 23.7), strict=True)
    },
    "widow_waist": 10.0,
    "widow_shoulder": 20.0,
    "widow_elbow": 15.0,
    "widow_forearm_roll": 2.0,
    "widow_wrist_angle": 5.0,
    "widow_wrist_rotate": 1.0,
    "widow_left_finger": 5.0,
    "widow_right_finger": 5.0,
}
"""URDF effort limits [N·m] or [N]; the URDF is authored with the same values.

Arm: robot_facts A.1. Legs: 23.7 N·m on all 12, the older unitree_ros Go1 of the authors' ``widowGo1.urdf``
(robot_facts B.5; the newer Go1 gives the calf 35.55 N·m)."""

INIT_BASE_HEIGHT = 0.42
"""Initial base height above the terrain origin at reset [m] (robot_facts C.3)."""
NOMINAL_STAND_HEIGHT = 0.3018 + FOOT_RADIUS
"""Trunk height over flat ground at the default pose [m] (robot_facts B.1: feet 0.3018 m below the hips)."""
