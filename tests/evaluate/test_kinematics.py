"""Arm kinematics (against the URDF and hand numbers) and the damped-least-squares IK of the baseline."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import torch
import yourdfpy

from legged_manip.evaluate.kinematics import ArmKinematics, IKCfg, ik_failure, read_chain, solve_ik
from legged_manip.robot import get_robot, joint_child_links

ROBOT = get_robot("widow_go1")
"""The robot of the hand numbers below."""

# ee_gripper_link at the zero arm pose in the trunk frame: mount (0.03, 0, 0.057) + waist 0.072 + shoulder 0.03865
# + elbow (0.04975, 0, 0.25) + forearm 0.175 + 0.075 + wrist 0.065 + tool 0.093575 (robot_facts A.4).
EE_AT_ZERO = (0.488325, 0.0, 0.41765)
SHOULDER_AXIS = (0.03, 0.0, 0.057 + 0.072 + 0.03865)  # the shoulder pitch axis in the trunk frame


@pytest.fixture(scope="module")
def kin() -> ArmKinematics:
    return ArmKinematics(ROBOT, dtype=torch.float64)


def test_chain_and_limits(kin: ArmKinematics) -> None:
    names = [j.name for j in read_chain(ROBOT.urdf_path, ROBOT.base_body, ROBOT.ee_body) if j.kind == "revolute"]
    assert tuple(names) == ROBOT.arm_joints
    assert kin.robot is ROBOT and kin.lower.shape == (ROBOT.num_arm_joints,)
    assert kin.lower[1].item() == pytest.approx(-1.8849556) and kin.upper[1].item() == pytest.approx(1.9896753)
    assert kin.lower[2].item() == pytest.approx(-2.146755) and kin.upper[2].item() == pytest.approx(1.6057029)


def test_fk_hand_numbers(kin: ArmKinematics) -> None:
    np.testing.assert_allclose(kin.ee_position(torch.zeros(1, 6)).numpy()[0], EE_AT_ZERO, atol=1e-9)
    # Waist +90 deg turns the arm to the left: x and y of the reach swap (about the waist axis at x = 0.03).
    q = torch.tensor([[math.pi / 2, 0, 0, 0, 0, 0]], dtype=torch.float64)
    np.testing.assert_allclose(kin.ee_position(q).numpy()[0], (0.03, 0.488325 - 0.03, 0.41765), atol=1e-9)
    # Shoulder +90 deg tips the whole arm forward about the shoulder axis:
    # (dx, dz) = (0.458325, 0.25) from the axis becomes (0.25, -0.458325)
    q = torch.tensor([[0, math.pi / 2, 0, 0, 0, 0]], dtype=torch.float64)
    dx, dz = EE_AT_ZERO[0] - SHOULDER_AXIS[0], EE_AT_ZERO[2] - SHOULDER_AXIS[2]
    np.testing.assert_allclose(kin.ee_position(q).numpy()[0], (SHOULDER_AXIS[0] + dz, 0.0, SHOULDER_AXIS[2] - dx),
                               atol=1e-9)


def test_fk_matches_the_urdf_library(kin: ArmKinematics) -> None:
    urdf = yourdfpy.URDF.load(str(ROBOT.urdf_path), build_scene_graph=True, load_meshes=False,
                              build_collision_scene_graph=False, load_collision_meshes=False)
    g = torch.Generator().manual_seed(3)
    q = kin.lower + (kin.upper - kin.lower) * torch.rand(5, 6, generator=g, dtype=torch.float64)
    ee = kin.ee_position(q).numpy()
    for i in range(5):
        urdf.update_cfg(dict(zip(ROBOT.arm_joints, q[i].tolist(), strict=True)))
        expected = np.asarray(urdf.get_transform(ROBOT.ee_body, ROBOT.base_body))[:3, 3]
        np.testing.assert_allclose(ee[i], expected, atol=1e-9)


def test_jacobian_matches_finite_differences(kin: ArmKinematics) -> None:
    q = torch.tensor([[0.3, -0.4, 0.7, 0.2, 0.5, -0.1]], dtype=torch.float64)
    jac, _ = kin.jacobian(q)
    eps = 1e-6
    for k in range(6):
        dq = torch.zeros_like(q)
        dq[0, k] = eps
        column = (kin.ee_position(q + dq) - kin.ee_position(q - dq)) / (2 * eps)
        np.testing.assert_allclose(jac[0, :, k].numpy(), column[0].numpy(), atol=1e-8)


def test_ik_reaches_reachable_points_within_tolerance(kin: ArmKinematics) -> None:
    cfg = IKCfg(tolerance=0.01)
    # Goals made from known configurations are reachable by construction.
    g = torch.Generator().manual_seed(0)
    q_true = torch.rand(16, 6, generator=g, dtype=torch.float64) * 1.6 - 0.8
    goals = kin.ee_position(q_true)
    failed, residual = ik_failure(kin, goals, torch.zeros(16, 6, dtype=torch.float64), cfg)
    assert not failed.any()
    assert residual.max().item() < cfg.tolerance
    q, _ = solve_ik(kin, goals, torch.zeros(16, 6, dtype=torch.float64), cfg)
    assert bool(((q >= kin.lower) & (q <= kin.upper)).all())


def test_ik_reports_unreachable_points_as_failures(kin: ArmKinematics) -> None:
    cfg = IKCfg(tolerance=0.01)
    # 0.9 m and 1.2 m from the shoulder axis: beyond the 0.6635 m reach (robot_facts A.4); the solver ends at full
    # stretch, so the residual is at least the distance minus the reach.
    direction = torch.tensor([[1.0, 0.0, 0.0], [0.0, 0.6, -0.8]], dtype=torch.float64)
    distance = torch.tensor([0.9, 1.2], dtype=torch.float64)
    goals = torch.tensor(SHOULDER_AXIS, dtype=torch.float64) + distance.unsqueeze(-1) * direction
    failed, residual = ik_failure(kin, goals, torch.zeros(2, 6, dtype=torch.float64), cfg)
    assert failed.tolist() == [True, True]
    assert (residual >= distance - 0.6635 - 1e-3).all()
    # Behind the robot but inside the reach (0.4 m from the shoulder axis): the solver gets there from the zero
    # pose (by turning the waist or leaning back), so it is no failure.
    ok, _ = ik_failure(kin, torch.tensor([[-0.35, 0.0, 0.3]], dtype=torch.float64),
                       torch.zeros(1, 6, dtype=torch.float64), cfg)
    assert ok.tolist() == [False]


def test_a_description_that_disagrees_with_its_urdf_is_refused() -> None:
    swapped = dataclasses.replace(ROBOT, arm_joints=tuple(reversed(ROBOT.arm_joints)))
    with pytest.raises(ValueError, match=r"arm chain joints .* differ from robot 'widow_go1''s arm_joints"):
        ArmKinematics(swapped)
    with pytest.raises(ValueError, match="is not below"):
        read_chain(ROBOT.urdf_path, ROBOT.ee_body, ROBOT.base_body)
    # The chain is the description's: another tip (the gripper body, 0.093575 m short of the EE) is another chain.
    short = dataclasses.replace(ROBOT, ee_body=ROBOT.gripper_body)
    np.testing.assert_allclose(ArmKinematics(short, dtype=torch.float64).ee_position(torch.zeros(1, 6)).numpy()[0],
                               (EE_AT_ZERO[0] - 0.093575, 0.0, EE_AT_ZERO[2]), atol=1e-9)


def test_joint_child_links() -> None:
    assert joint_child_links(ROBOT.urdf_path, ("widow_waist", "widow_left_finger")) == ("shoulder_link",
                                                                                        "left_finger_link")
    with pytest.raises(ValueError, match=r"has no joint\(s\) \['nope'\]"):
        joint_child_links(ROBOT.urdf_path, ("widow_waist", "nope"))
