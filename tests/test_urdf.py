"""Checks on the authored robot description ``resources/robots/widow_go1/widow_go1.urdf``.

Expected numbers come from the robot facts: Go1 kinematics (unitree_ros go1_description, B.1), Go1 masses and limits
of the older unitree_ros Go1 inside the authors' widowGo1.urdf (B.5), WidowX 250s kinematics/masses (Interbotix wx250s
description) and the arm mount pose (0.03, 0, 0.057) on the trunk.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pytest
import yourdfpy

from legged_manip.robot import widow_go1

ARM_LINKS = (
    "arm_base_link",
    "shoulder_link",
    "upper_arm_link",
    "upper_forearm_link",
    "lower_forearm_link",
    "wrist_link",
    "gripper_link",
    "ee_arm_link",
    "gripper_prop_link",
    "gripper_bar_link",
    "fingers_link",
    "left_finger_link",
    "right_finger_link",
    "ee_gripper_link",
)

ROBOT = widow_go1()
"""The robot of the default task."""

# Go1 as in the authors' widowGo1.urdf (robot_facts B.5, no rotor links): trunk 5.204 + imu 0.001
# + 4 legs x (hip 0.591 + thigh 0.92 + calf 0.131 + foot 0.06 = 1.702) = 5.205 + 6.808 = 12.013 kg, the published total.
GO1_MASS = 12.013
# WidowX 250s: the 11 real links of the Interbotix description sum to 2.134879 kg; the three frame-only links
# (ee_arm_link, fingers_link, ee_gripper_link) carry 1e-6 kg each here instead of the published 1 g.
ARM_MASS = 2.134879
TOTAL_MASS = GO1_MASS + ARM_MASS  # 14.147879 kg; the authors' file, with 1 g frame links, totals 14.150879 kg
# Leg joint limits of that Go1 (robot_facts B.5): (lower, upper) [rad], the same on all four legs.
LEG_LIMITS = {"hip": (-1.0471976, 1.0471976), "thigh": (-0.6632251, 2.9670597), "calf": (-2.7227136, -0.8377580)}
LEG_VELOCITY = 30.1  # [rad/s] on all 12 leg joints

# ee_gripper_link at zero arm pose in the trunk frame: mount (0.03, 0, 0.057) + waist 0.072 + shoulder 0.03865
# + elbow (0.04975, 0, 0.25) + 0.175 + 0.075 + 0.065 + 0.093575 along x.
EE_AT_ZERO = (0.488325, 0.0, 0.41765)

# Foot centres in the trunk frame at the default leg pose (hip -/+0.1, thigh 0.8, calf -1.5).
FEET_AT_DEFAULT = {
    "FR": (0.1725, -0.1574, -0.3018),
    "FL": (0.1725, 0.1574, -0.3018),
    "RR": (-0.2037, -0.1574, -0.3018),
    "RL": (-0.2037, 0.1574, -0.3018),
}


@pytest.fixture(scope="module")
def urdf() -> yourdfpy.URDF:
    return yourdfpy.URDF.load(
        str(ROBOT.urdf_path),
        build_scene_graph=True,
        load_meshes=False,
        build_collision_scene_graph=False,
        load_collision_meshes=False,
    )


def _pos(urdf: yourdfpy.URDF, frame: str) -> np.ndarray:
    return np.asarray(urdf.get_transform(frame, "trunk"))[:3, 3]


def test_strict_xml() -> None:
    root = ET.parse(ROBOT.urdf_path).getroot()  # raises on malformed XML, which yourdfpy would silently work around
    assert root.tag == "robot"
    assert root.attrib["name"] == "widow_go1"


def test_parses_with_trunk_root(urdf: yourdfpy.URDF) -> None:
    assert urdf.robot.name == "widow_go1"
    assert urdf.base_link == "trunk"
    assert urdf.validate()
    names = {link.name for link in urdf.robot.links}
    assert "base" not in names
    assert set(ARM_LINKS) <= names


def test_actuated_joint_order(urdf: yourdfpy.URDF) -> None:
    assert tuple(urdf.actuated_joint_names) == ROBOT.actuated_joints + ROBOT.finger_joints
    assert all(j.mimic is None for j in urdf.robot.joints)


def test_effort_limits(urdf: yourdfpy.URDF) -> None:
    efforts = {name: urdf.joint_map[name].limit.effort for name in urdf.actuated_joint_names}
    assert efforts == pytest.approx(ROBOT.effort_limits, abs=1e-12)
    assert set(efforts) == set(ROBOT.effort_limits)


def test_leg_joint_limits(urdf: yourdfpy.URDF) -> None:
    for name in ROBOT.leg_joints:
        limit = urdf.joint_map[name].limit
        lower, upper = LEG_LIMITS[name.split("_")[1]]
        assert (limit.lower, limit.upper) == pytest.approx((lower, upper), abs=1e-7), name
        assert limit.velocity == pytest.approx(LEG_VELOCITY), name
    lower, upper = np.array([LEG_LIMITS[name.split("_")[1]] for name in ROBOT.leg_joints]).T
    assert np.all((lower < ROBOT.default_leg_pos) & (np.asarray(ROBOT.default_leg_pos) < upper))


def test_no_rotor_links(urdf: yourdfpy.URDF) -> None:
    assert not any("rotor" in link.name for link in urdf.robot.links)
    assert not any("rotor" in joint.name for joint in urdf.robot.joints)


def test_no_joint_dynamics(urdf: yourdfpy.URDF) -> None:
    assert all(j.dynamics is None for j in urdf.robot.joints)


def test_only_primitive_geometry(urdf: yourdfpy.URDF) -> None:
    for link in urdf.robot.links:
        for geom in [*link.visuals, *link.collisions]:
            assert geom.geometry.mesh is None, link.name


def test_ee_at_zero_arm_pose(urdf: yourdfpy.URDF) -> None:
    for leg_pose in (np.zeros(len(ROBOT.leg_joints)), np.asarray(ROBOT.default_leg_pos)):
        cfg = dict(zip(ROBOT.leg_joints, leg_pose, strict=True))
        cfg |= {name: 0.0 for name in ROBOT.actuated_joints if name not in cfg}
        urdf.update_cfg(cfg)
        np.testing.assert_allclose(_pos(urdf, "ee_gripper_link"), EE_AT_ZERO, atol=1e-6)  # well inside 1 mm


def test_feet_at_default_pose(urdf: yourdfpy.URDF) -> None:
    urdf.update_cfg(dict(zip(ROBOT.leg_joints, ROBOT.default_leg_pos, strict=True)))
    for leg in ROBOT.legs:
        np.testing.assert_allclose(_pos(urdf, f"{leg}_foot"), FEET_AT_DEFAULT[leg], atol=1e-3, err_msg=leg)


def test_masses(urdf: yourdfpy.URDF) -> None:
    masses = {link.name: link.inertial.mass for link in urdf.robot.links}
    arm = sum(m for name, m in masses.items() if name in ARM_LINKS)
    go1 = sum(m for name, m in masses.items() if name not in ARM_LINKS)
    assert go1 == pytest.approx(GO1_MASS, abs=1e-3)
    assert arm == pytest.approx(ARM_MASS, abs=1e-3)
    assert go1 + arm == pytest.approx(TOTAL_MASS, abs=2e-3)
    for name in ("ee_arm_link", "fingers_link", "ee_gripper_link"):
        assert masses[name] <= 1e-6


def test_inertias_physical(urdf: yourdfpy.URDF) -> None:
    for link in urdf.robot.links:
        inertial = link.inertial
        assert inertial is not None, link.name
        assert inertial.mass > 0, link.name
        inertia = np.asarray(inertial.inertia, dtype=float)
        assert inertia.shape == (3, 3), link.name
        np.testing.assert_allclose(inertia, inertia.T, rtol=0, atol=0, err_msg=link.name)
        moments = np.linalg.eigvalsh(inertia)
        assert moments.min() > 0, link.name
        tol = 1e-12 * moments.max()
        a, b, c = moments
        assert a + b >= c - tol, link.name
        assert a + c >= b - tol, link.name
        assert b + c >= a - tol, link.name
