"""The robot as one description object: joint and body names, orders, defaults, gains and limits.

A :class:`RobotDescription` is passed to whatever needs robot facts (the simulator builds from it, the env, the
rewards, the observation layout, the deploy runtime and the evaluations read it from there); nothing else holds
robot numbers. Every index used elsewhere derives from its name tuples; there are no magic indices.
A robot is registered by name (``ROBOTS``), so a config can name it (``--env.sim.robot``) and a run record it.

The Go1 + WidowX 250s description (:func:`widow_go1`) takes its numbers from ``robot_facts.md`` (kinematics) and the
paper's supplementary material (gains, default pose).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from types import MappingProxyType

from legged_manip import RESOURCES_DIR

Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class RobotDescription:
    """A legged manipulator: legs of identical joint kinds, one arm, two prismatic fingers, a floating base.

    Joint order (the policy's, and the URDF's): every leg's joints in ``legs`` order, then the arm, then the
    fingers. Vectors over the actuated joints are legs then arm; 20-wide joint blocks add the fingers.
    """

    name: str
    """Registry name (``ROBOTS``)."""
    urdf_path: Path
    """The robot file; its joints must appear in the order above."""
    legs: tuple[str, ...]
    """Leg prefixes in policy order."""
    leg_joint_kinds: tuple[str, ...]
    """Joint kinds of every leg, proximal first; joint names are ``{leg}_{kind}_joint``."""
    arm_joints: tuple[str, ...]
    """Arm joints in policy order."""
    finger_joints: tuple[str, ...]
    """The two prismatic finger joints (not driven by the policy; held by a stiff PD)."""
    wrapped_joint: str
    """The arm joint without limits whose position offset is wrapped to [-pi, pi) in observations."""
    base_body: str
    """The floating-base body."""
    gripper_body: str
    """The body the end effector is welded to."""
    ee_body: str
    """The end-effector frame."""
    foot_offset_in_calf: Vec3
    """Foot centre in its calf frame [m]; feet are welded to the calves (``{leg}_calf`` / ``{leg}_foot``)."""
    ee_offset_in_gripper: Vec3
    """End-effector origin in the gripper frame [m]."""
    nominal_feet_xy: tuple[tuple[float, float], ...]
    """Foot centres in the base frame at the default pose [m], x and y, one per leg in ``legs`` order."""
    foot_radius: float
    """Foot collision sphere radius [m]."""
    foot_mass: float
    """Mass of one foot link [kg] (welded to its calf; the emulated foot force sensor is this mass x the foot's
    acceleration)."""
    arm_mount_xyz: Vec3
    """Arm base pose in the base frame [m]."""
    arm_base_mass: float
    """Mass of the arm's base link [kg]; welded to the base, so merged into it in simulation."""
    arm_base_com_in_base: Vec3
    """COM of the arm's base link in the base frame [m]."""
    default_leg_pos: tuple[float, ...]
    """Default leg joint targets [rad], in leg-joint order."""
    default_arm_pos: tuple[float, ...]
    """Default arm joint targets [rad]."""
    finger_open: float
    """Finger slide position when fully open [m] (left finger; the right one is mirrored)."""
    finger_closed: float
    """Finger slide position when closed [m]."""
    leg_kp: float
    """Leg PD stiffness [N·m/rad]."""
    leg_kd: float
    """Leg PD damping [N·m·s/rad]."""
    arm_kp: float
    """Arm PD stiffness [N·m/rad]."""
    arm_kd: float
    """Arm PD damping [N·m·s/rad]."""
    finger_kp: float
    """Finger PD stiffness [N/m]."""
    finger_kd: float
    """Finger PD damping [N·s/m]."""
    armature_leg: float
    """Reflected rotor inertia of each leg joint [kg·m²]."""
    armature_arm: float
    """Reflected rotor inertia of each arm joint [kg·m²]."""
    effort_limits: Mapping[str, float]
    """Effort limit of every joint [N·m] or [N]; the URDF is authored with the same values."""
    init_base_height: float
    """Initial base height above the terrain origin at reset [m]."""
    nominal_stand_height: float
    """Base height over flat ground at the default pose [m]."""
    hip_kind: str = "hip"
    """The leg-joint kind of the abduction joints (penalized by the hip reward term)."""
    mirror_leg_pairs: tuple[tuple[str, str], ...] = ()
    """Legs that swap places under the left-right mirror (the base's xz-plane), every leg in exactly one pair;
    empty: the robot declares no mirror (:meth:`joint_mirror` raises)."""
    mirror_negated_kinds: tuple[str, ...] = ()
    """Leg-joint kinds whose angle changes sign under the mirror: those about the base's x or z axis."""
    mirror_negated_arm_joints: tuple[str, ...] = ()
    """Arm joints (on the mirror plane) whose angle changes sign under the mirror: those about x or z. The two
    fingers slide along one axis in opposite directions, so they swap and change sign."""

    def __post_init__(self) -> None:
        """Check that the name tuples and the per-joint values agree; raises ValueError naming the field."""
        object.__setattr__(self, "effort_limits", MappingProxyType(dict(self.effort_limits)))
        checks = (
            ("default_leg_pos", len(self.default_leg_pos), self.num_leg_joints),
            ("default_arm_pos", len(self.default_arm_pos), self.num_arm_joints),
            ("nominal_feet_xy", len(self.nominal_feet_xy), len(self.legs)),
            ("finger_joints", len(self.finger_joints), 2),
        )
        for name, got, want in checks:
            if got != want:
                raise ValueError(f"robot {self.name!r}: {name} has {got} entries, expected {want}")
        missing = [j for j in self.all_joints if j not in self.effort_limits]
        if missing:
            raise ValueError(f"robot {self.name!r}: effort_limits lacks {missing}")
        if self.wrapped_joint not in self.arm_joints:
            raise ValueError(f"robot {self.name!r}: wrapped_joint {self.wrapped_joint!r} is not one of "
                             f"{self.arm_joints}")
        if self.hip_kind not in self.leg_joint_kinds:
            raise ValueError(f"robot {self.name!r}: hip_kind {self.hip_kind!r} is not one of {self.leg_joint_kinds}")
        if not 0.0 <= self.finger_closed < self.finger_open:
            raise ValueError(f"robot {self.name!r}: finger_closed {self.finger_closed} must lie in "
                             f"[0, finger_open {self.finger_open})")
        paired = [leg for pair in self.mirror_leg_pairs for leg in pair]
        if self.mirror_leg_pairs and sorted(paired) != sorted(self.legs):
            raise ValueError(f"robot {self.name!r}: mirror_leg_pairs {self.mirror_leg_pairs} must hold every leg of "
                             f"{self.legs} exactly once")
        for field_name, names, known in (("mirror_negated_kinds", self.mirror_negated_kinds, self.leg_joint_kinds),
                                         ("mirror_negated_arm_joints", self.mirror_negated_arm_joints,
                                          self.arm_joints)):
            unknown = [n for n in names if n not in known]
            if unknown:
                raise ValueError(f"robot {self.name!r}: {field_name} names {unknown}, not among {known}")

    # -- derived names and orders ---------------------------------------------------------------------------------
    @cached_property
    def leg_joints(self) -> tuple[str, ...]:
        """Leg joints in policy order: every leg's kinds, legs in ``legs`` order."""
        return tuple(f"{leg}_{kind}_joint" for leg in self.legs for kind in self.leg_joint_kinds)

    @cached_property
    def actuated_joints(self) -> tuple[str, ...]:
        """The joints the policy drives, in policy order (legs, then arm)."""
        return self.leg_joints + self.arm_joints

    @cached_property
    def all_joints(self) -> tuple[str, ...]:
        """All non-root joints in policy order: the actuated ones, then the fingers (the observation's blocks)."""
        return self.actuated_joints + self.finger_joints

    @property
    def num_legs(self) -> int:
        """Number of legs (and feet)."""
        return len(self.legs)

    @property
    def num_leg_joints(self) -> int:
        """Number of leg joints."""
        return len(self.legs) * len(self.leg_joint_kinds)

    @property
    def num_arm_joints(self) -> int:
        """Number of arm joints."""
        return len(self.arm_joints)

    @property
    def num_actuated(self) -> int:
        """Number of joints the policy drives."""
        return self.num_leg_joints + self.num_arm_joints

    @property
    def num_joints(self) -> int:
        """Number of non-root joints, fingers included."""
        return self.num_actuated + len(self.finger_joints)

    @property
    def leg_slice(self) -> slice:
        """Leg joints inside any vector in policy order."""
        return slice(0, self.num_leg_joints)

    @property
    def arm_slice(self) -> slice:
        """Arm joints inside any vector in policy order."""
        return slice(self.num_leg_joints, self.num_actuated)

    @property
    def finger_slice(self) -> slice:
        """Finger joints inside a full joint vector in policy order."""
        return slice(self.num_actuated, self.num_joints)

    @cached_property
    def hip_indices(self) -> tuple[int, ...]:
        """Policy-order indices of the abduction (``hip_kind``) joints, one per leg."""
        return tuple(i for i, name in enumerate(self.leg_joints) if f"_{self.hip_kind}_joint" in name)

    @cached_property
    def foot_bodies(self) -> tuple[str, ...]:
        """Foot bodies in policy leg order."""
        return tuple(f"{leg}_foot" for leg in self.legs)

    @cached_property
    def calf_bodies(self) -> tuple[str, ...]:
        """Calf bodies in policy leg order (a foot is welded to its calf)."""
        return tuple(f"{leg}_calf" for leg in self.legs)

    @property
    def has_mirror(self) -> bool:
        """Whether the robot declares its left-right mirror (``mirror_leg_pairs``)."""
        return bool(self.mirror_leg_pairs)

    def _mirror_partners(self) -> dict[str, str]:
        """Each leg's mirror partner; raises ValueError when the robot declares no mirror."""
        if not self.has_mirror:
            raise ValueError(f"robot {self.name!r} declares no left-right mirror (mirror_leg_pairs is empty)")
        partner = {}
        for a, b in self.mirror_leg_pairs:
            partner[a], partner[b] = b, a
        return partner

    def joint_mirror(self) -> tuple[tuple[int, float], ...]:
        """The left-right mirror of a full joint vector (:attr:`all_joints` order): entry ``i`` is ``(j, sign)``,
        so that the mirrored vector's joint ``i`` is ``sign x`` joint ``j`` of the original. Vectors over the
        actuated joints use the first :attr:`num_actuated` entries (no actuated joint maps to a finger).

        Raises:
            ValueError: the robot declares no mirror.
        """
        partner = self._mirror_partners()
        index = {name: i for i, name in enumerate(self.all_joints)}
        out = []
        for leg in self.legs:
            for kind in self.leg_joint_kinds:
                sign = -1.0 if kind in self.mirror_negated_kinds else 1.0
                out.append((index[f"{partner[leg]}_{kind}_joint"], sign))
        for joint in self.arm_joints:
            out.append((index[joint], -1.0 if joint in self.mirror_negated_arm_joints else 1.0))
        left, right = self.finger_joints
        out += [(index[right], -1.0), (index[left], -1.0)]
        return tuple(out)

    @cached_property
    def leg_mirror(self) -> tuple[int, ...]:
        """The left-right mirror of a per-leg vector (``legs`` order): entry ``i`` is the leg it takes from.

        Raises:
            ValueError: the robot declares no mirror.
        """
        partner = self._mirror_partners()
        return tuple(self.legs.index(partner[leg]) for leg in self.legs)

    @property
    def default_actuated_pos(self) -> tuple[float, ...]:
        """Default targets of the actuated joints [rad], legs then arm."""
        return self.default_leg_pos + self.default_arm_pos

    @property
    def wrapped_index(self) -> int:
        """Index of ``wrapped_joint`` in a full joint block."""
        return self.all_joints.index(self.wrapped_joint)

    def stand_height_range(self) -> tuple[float, float]:
        """Base height [m] expected for this robot standing at the default pose: nominal -5 cm / +3 cm."""
        return self.nominal_stand_height - 0.05, self.nominal_stand_height + 0.03


def widow_go1() -> RobotDescription:
    """The Unitree Go1 with the Interbotix WidowX 250s on its back (``resources/robots/widow_go1``).

    Kinematics and inertia: ``robot_facts.md``; gains and default pose: the paper's supplementary, section 3.
    Leg efforts 23.7 N·m on all 12 joints, the older unitree_ros Go1 of the authors' ``widowGo1.urdf``
    (robot_facts B.5; the newer Go1 gives the calf 35.55 N·m); arm efforts robot_facts A.1.
    """
    legs = ("FR", "FL", "RR", "RL")
    kinds = ("hip", "thigh", "calf")
    foot_radius = 0.02
    return RobotDescription(
        name="widow_go1",
        urdf_path=RESOURCES_DIR / "robots" / "widow_go1" / "widow_go1.urdf",
        legs=legs,
        leg_joint_kinds=kinds,
        arm_joints=("widow_waist", "widow_shoulder", "widow_elbow", "widow_forearm_roll", "widow_wrist_angle",
                    "widow_wrist_rotate"),
        finger_joints=("widow_left_finger", "widow_right_finger"),
        wrapped_joint="widow_waist",
        base_body="trunk",
        gripper_body="gripper_link",  # wrist_rotate's child
        ee_body="ee_gripper_link",
        foot_offset_in_calf=(0.0, 0.0, -0.213),  # robot_facts B.1, ``*_foot_fixed``
        ee_offset_in_gripper=(0.093575, 0.0, 0.0),  # robot_facts A.4
        nominal_feet_xy=((0.1725, -0.1574), (0.1725, 0.1574), (-0.2037, -0.1574), (-0.2037, 0.1574)),  # B.1
        foot_radius=foot_radius,  # robot_facts B.1
        foot_mass=0.06,  # robot_facts B.2, ``*_foot`` (the authors' URDF)
        arm_mount_xyz=(0.03, 0.0, 0.057),  # robot_facts C.1
        arm_base_mass=0.538736,  # robot_facts A.2
        arm_base_com_in_base=(0.03 - 0.0380446, 0.000613892, 0.057 + 0.0193354),  # mount (C.1) + link COM (A.2)
        default_leg_pos=(-0.1, 0.8, -1.5, 0.1, 0.8, -1.5, -0.1, 0.8, -1.5, 0.1, 0.8, -1.5),
        default_arm_pos=(0.0,) * 6,
        finger_open=0.037,
        finger_closed=0.015,
        leg_kp=50.0,
        leg_kd=1.0,
        arm_kp=5.0,
        arm_kd=0.5,
        finger_kp=200.0,  # ours: a stiff hold at the commanded opening (the fingers are not in the policy)
        finger_kd=5.0,
        armature_leg=0.01,  # MuJoCo Menagerie's Go1
        # Keeps the explicit 200 Hz PD stable on the light wrist (explicit damping needs Kd dt / I < 2); the reference
        # asset got the same effect from 1e-3 kg·m² dummy links
        armature_arm=0.01,
        effort_limits={
            **{f"{leg}_{kind}_joint": 23.7 for leg in legs for kind in kinds},
            "widow_waist": 10.0,
            "widow_shoulder": 20.0,
            "widow_elbow": 15.0,
            "widow_forearm_roll": 2.0,
            "widow_wrist_angle": 5.0,
            "widow_wrist_rotate": 1.0,
            "widow_left_finger": 5.0,
            "widow_right_finger": 5.0,
        },
        init_base_height=0.42,  # robot_facts C.3
        nominal_stand_height=0.3018 + foot_radius,  # robot_facts B.1: feet 0.3018 m below the hips
        # The left-right mirror: the Go1 is symmetric about its xz-plane and the arm sits on it (robot_facts C.1,
        # y = 0); the abduction joints turn about x, the waist about z, the forearm roll and wrist rotate about x
        mirror_leg_pairs=(("FR", "FL"), ("RR", "RL")),
        mirror_negated_kinds=("hip",),
        mirror_negated_arm_joints=("widow_waist", "widow_forearm_roll", "widow_wrist_rotate"),
    )


def joint_child_links(urdf_path: Path | str, joints: Sequence[str]) -> tuple[str, ...]:
    """The child link of every joint of ``joints``, in that order, parsed from the URDF.

    Raises:
        ValueError: naming the joints the URDF lacks.
    """
    tree = ET.parse(urdf_path).getroot()
    child = {j.attrib["name"]: j.find("child").attrib["link"] for j in tree.iter("joint")}  # type: ignore[union-attr]
    missing = [name for name in joints if name not in child]
    if missing:
        raise ValueError(f"{urdf_path} has no joint(s) {missing}")
    return tuple(child[name] for name in joints)


def arm_link_bodies(robot: RobotDescription) -> tuple[str, ...]:
    """The arm's moving links of ``robot``: the child links of its arm and finger joints, in joint order (the arm's
    base link is welded to the base body and merged into it in simulation)."""
    return joint_child_links(robot.urdf_path, robot.arm_joints + robot.finger_joints)


def arm_and_body_indices(body_names: Sequence[str], robot: RobotDescription) -> tuple[list[int], list[int]]:
    """Per-world indices of the arm's links (:func:`arm_link_bodies`) and of the base body plus the leg links
    (bodies named ``{leg}_*``), from the simulator's body names: the two sides of a self-collision.

    Raises:
        ValueError: naming the arm links the simulator lacks.
    """
    links = arm_link_bodies(robot)
    missing = [b for b in links if b not in body_names]
    if missing:
        raise ValueError(f"the simulator has no bodies {missing} of robot {robot.name!r}'s arm")
    arm = [body_names.index(b) for b in links]
    body = [i for i, b in enumerate(body_names) if b == robot.base_body or b.split("_")[0] in robot.legs]
    return arm, body


ROBOTS: dict[str, Callable[[], RobotDescription]] = {"widow_go1": widow_go1}
"""Registered robot descriptions by name; add a factory here (or with :func:`register_robot`) for a new robot."""

_CACHE: dict[str, RobotDescription] = {}


def register_robot(name: str, factory: Callable[[], RobotDescription]) -> None:
    """Register a robot description factory under ``name``; a name may be registered once."""
    if name in ROBOTS:
        raise ValueError(f"robot {name!r} is already registered")
    ROBOTS[name] = factory


def get_robot(name: str) -> RobotDescription:
    """The registered robot ``name`` (built once).

    Raises:
        KeyError: naming the unknown robot and listing the registered ones.
    """
    if name not in ROBOTS:
        raise KeyError(f"no robot {name!r}; registered robots are {sorted(ROBOTS)}")
    if name not in _CACHE:
        _CACHE[name] = ROBOTS[name]()
        if _CACHE[name].name != name:
            raise ValueError(f"robot factory registered as {name!r} builds a description named {_CACHE[name].name!r}")
    return _CACHE[name]


DEFAULT_ROBOT = "widow_go1"
"""The robot of the default task."""
