"""The left-right mirror of the task: the robot's joint map against its kinematics, the observation and action
mirrors by hand, and a mirrored world that moves as the mirror image of the original (MuJoCo C)."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest
import torch
from tensordict import TensorDict

from legged_manip.envs.observations import HEIGHT_SCAN_DIM, height_scan_points, obs_layouts
from legged_manip.envs.symmetry import SignedPermutation, TaskMirror, block_rules, layout_mirror
from legged_manip.robot import widow_go1
from legged_manip.sim.config import TerrainCfg
from legged_manip.sim.mjcf import MujocoSimCfg, build_model

ROBOT = widow_go1()
LAYOUTS = obs_layouts(ROBOT)
REFLECT = np.diag([1.0, -1.0, 1.0])
"""The mirror through the base's xz-plane."""


def _task_mirror(critic_velocity: bool = False, critic_scan: bool = False) -> TaskMirror:
    default = torch.tensor((*ROBOT.default_actuated_pos, ROBOT.finger_open, -ROBOT.finger_open))
    critic = LAYOUTS.policy.blocks + LAYOUTS.privileged.blocks + ((("base_lin_vel", 3),) if critic_velocity else ())
    critic += (("height_scan", HEIGHT_SCAN_DIM),) if critic_scan else ()
    return TaskMirror(ROBOT, LAYOUTS.policy, LAYOUTS.privileged, critic, default)


def test_joint_mirror_matches_the_kinematics_of_the_robot_file() -> None:
    """At the zero pose (itself symmetric), every joint's partner sits at its mirror image, and the sign is the one
    the mirrored axis asks for: a hinge's axis is an axial vector (mirrors to -R a), a slide's a polar one (R a)."""
    model = build_model(ROBOT, MujocoSimCfg())
    data = mujoco.MjData(model)
    data.qpos[:] = 0.0
    data.qpos[3] = 1.0  # identity base quaternion (w first)
    mujoco.mj_kinematics(model, data)
    jid = {name: mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name) for name in ROBOT.all_joints}
    signs = []
    for i, (j, sign) in enumerate(ROBOT.joint_mirror()):
        mine, partner = jid[ROBOT.all_joints[i]], jid[ROBOT.all_joints[j]]
        np.testing.assert_allclose(data.xanchor[partner], REFLECT @ data.xanchor[mine], atol=1e-9)
        axis = REFLECT @ data.xaxis[mine]
        if model.jnt_type[mine] == mujoco.mjtJoint.mjJNT_HINGE:
            axis = -axis
        alignment = float(axis @ data.xaxis[partner])
        assert abs(abs(alignment) - 1.0) < 1e-9, ROBOT.all_joints[i]
        assert sign == np.sign(alignment), ROBOT.all_joints[i]
        signs.append(sign)
    # Not every sign is +1, so the check above can tell a sign from its opposite
    assert signs.count(-1.0) == 4 + 3 + 2  # the hips, waist / forearm roll / wrist rotate, the fingers


def test_joint_mirror_by_hand() -> None:
    mirror = dict(enumerate(ROBOT.joint_mirror()))
    name = ROBOT.all_joints.index
    assert mirror[name("FR_hip_joint")] == (name("FL_hip_joint"), -1.0)
    assert mirror[name("RL_calf_joint")] == (name("RR_calf_joint"), 1.0)
    assert mirror[name("widow_waist")] == (name("widow_waist"), -1.0)
    assert mirror[name("widow_elbow")] == (name("widow_elbow"), 1.0)
    assert mirror[name("widow_left_finger")] == (name("widow_right_finger"), -1.0)
    assert ROBOT.leg_mirror == (1, 0, 3, 2)
    with pytest.raises(ValueError, match="declares no left-right mirror"):
        dataclasses.replace(ROBOT, mirror_leg_pairs=()).joint_mirror()
    with pytest.raises(ValueError, match="every leg"):
        dataclasses.replace(ROBOT, mirror_leg_pairs=(("FR", "FL"),))


def test_policy_observation_mirror_by_hand() -> None:
    """Known values in named slots land where the mirror sends them, with the sign it gives them."""
    mirror = _task_mirror()
    p = LAYOUTS.policy
    s = torch.zeros(1, p.dim)
    s[0, p.slice("base_roll_pitch")] = torch.tensor([0.1, 0.2])
    s[0, p.slice("base_ang_vel")] = torch.tensor([0.3, 0.4, 0.5])
    joints = p.slice("joint_pos").start
    s[0, joints + ROBOT.all_joints.index("FR_hip_joint")] = 0.05
    s[0, joints + ROBOT.all_joints.index("FL_thigh_joint")] = 0.07
    s[0, p.slice("foot_contacts")] = torch.tensor([1.0, 0.0, 0.0, 1.0])
    s[0, p.slice("vel_commands")] = torch.tensor([0.6, 0.8])
    s[0, p.slice("ee_goal_sphere")] = torch.tensor([0.5, -0.3, 0.9])
    m = mirror.policy(s)
    torch.testing.assert_close(m[0, p.slice("base_roll_pitch")], torch.tensor([-0.1, 0.2]))
    torch.testing.assert_close(m[0, p.slice("base_ang_vel")], torch.tensor([-0.3, 0.4, -0.5]))
    assert float(m[0, joints + ROBOT.all_joints.index("FL_hip_joint")]) == pytest.approx(-0.05)
    assert float(m[0, joints + ROBOT.all_joints.index("FR_thigh_joint")]) == pytest.approx(0.07)
    assert float(m[0, joints + ROBOT.all_joints.index("FR_hip_joint")]) == 0.0
    torch.testing.assert_close(m[0, p.slice("foot_contacts")], torch.tensor([0.0, 1.0, 1.0, 0.0]))
    torch.testing.assert_close(m[0, p.slice("vel_commands")], torch.tensor([0.6, -0.8]))
    torch.testing.assert_close(m[0, p.slice("ee_goal_sphere")], torch.tensor([0.5, -0.3, -0.9]))


def test_privileged_mirror_by_hand() -> None:
    mirror = _task_mirror()
    e = LAYOUTS.privileged
    x = torch.zeros(1, e.dim)
    x[0, e.slice("com_offset")] = torch.tensor([0.01, 0.02, 0.03])
    x[0, e.slice("friction")] = 0.8
    x[0, e.slice("motor_strength").start + ROBOT.actuated_joints.index("RR_thigh_joint")] = -0.1
    m = mirror.privileged(x)
    torch.testing.assert_close(m[0, e.slice("com_offset")], torch.tensor([0.01, -0.02, 0.03]))
    assert float(m[0, e.slice("friction")]) == pytest.approx(0.8)
    strength = m[0, e.slice("motor_strength")]
    assert float(strength[ROBOT.actuated_joints.index("RL_thigh_joint")]) == pytest.approx(-0.1)  # a gain: no sign
    assert float(strength.abs().sum()) == pytest.approx(0.1)


def test_height_scan_mirror_by_hand() -> None:
    """The mirrored scan at point (x, y) reads the original's (x, -y); the middle column (y 0) stays."""
    mirror = _task_mirror(critic_velocity=True, critic_scan=True)
    points = height_scan_points()
    scan = points[:, 0] + 10.0 * points[:, 1]  # a value that names its point
    critic = torch.cat((torch.zeros(LAYOUTS.policy.dim + LAYOUTS.privileged.dim + 3), scan)).unsqueeze(0)
    mirrored = mirror.critic(critic)[0, -HEIGHT_SCAN_DIM:]
    torch.testing.assert_close(mirrored, points[:, 0] - 10.0 * points[:, 1])


def test_ee_error_mirror_by_hand() -> None:
    """The ``ee_error`` group (goal less EE in the goal frame) keeps x and z and flips y."""
    mirror = _task_mirror()
    obs = TensorDict({"ee_error": torch.tensor([[0.05, -0.02, -0.30]])}, batch_size=[1])
    torch.testing.assert_close(mirror.observations(obs)["ee_error"], torch.tensor([[0.05, 0.02, -0.30]]))


def test_actor_height_scan_mirror_by_hand() -> None:
    """The actor's ``height_scan`` group mirrors as the critic's scan block: point (x, y) reads (x, -y)."""
    mirror = _task_mirror()
    points = height_scan_points()
    obs = TensorDict({"height_scan": (points[:, 0] + 10.0 * points[:, 1]).unsqueeze(0)}, batch_size=[1])
    torch.testing.assert_close(mirror.observations(obs)["height_scan"][0], points[:, 0] - 10.0 * points[:, 1])


@pytest.mark.parametrize(("critic_velocity", "critic_scan"), [(False, False), (True, False), (True, True)])
def test_every_mirror_is_its_own_inverse_on_every_group(critic_velocity: bool, critic_scan: bool) -> None:
    mirror = _task_mirror(critic_velocity, critic_scan)
    g = torch.Generator().manual_seed(0)
    critic_dim = (LAYOUTS.policy.dim + LAYOUTS.privileged.dim + (3 if critic_velocity else 0)
                  + (HEIGHT_SCAN_DIM if critic_scan else 0))
    obs = TensorDict({"policy": torch.randn(5, LAYOUTS.policy.dim, generator=g),
                      "privileged": torch.randn(5, LAYOUTS.privileged.dim, generator=g),
                      "history": torch.randn(5, 7, LAYOUTS.policy.dim, generator=g),
                      "critic": torch.randn(5, critic_dim, generator=g)}, batch_size=[5])
    twice = mirror.observations(mirror.observations(obs))
    for key in list(obs.keys()):
        torch.testing.assert_close(twice[key], obs[key])
        assert not torch.allclose(mirror.observations(obs)[key], obs[key])
    history = mirror.observations(obs)["history"]
    torch.testing.assert_close(history[:, 3], mirror.policy(obs["history"][:, 3]))
    a = torch.randn(5, ROBOT.num_actuated, generator=g)
    torch.testing.assert_close(mirror.actions(mirror.actions(a)), a)
    with pytest.raises(KeyError, match="no mirror for observation group"):
        mirror.observations(TensorDict({"extra": torch.zeros(5, 2)}, batch_size=[5]))


def test_a_block_without_a_rule_or_an_asymmetric_default_pose_is_refused() -> None:
    with pytest.raises(ValueError, match="'new_block' has no mirror rule"):
        layout_mirror((("vel_commands", 2), ("new_block", 1)), block_rules(ROBOT))
    with pytest.raises(ValueError, match="must permute"):
        SignedPermutation.of([(0, 1.0), (0, 1.0)])
    crooked = torch.tensor((*ROBOT.default_actuated_pos, ROBOT.finger_open, -ROBOT.finger_open))
    crooked[0] += 0.2  # FR's hip only
    with pytest.raises(ValueError, match="not its own mirror"):
        TaskMirror(ROBOT, LAYOUTS.policy, LAYOUTS.privileged, LAYOUTS.policy.blocks + LAYOUTS.privileged.blocks,
                   crooked)


@pytest.mark.slow
def test_a_mirrored_world_moves_as_the_mirror_image_of_the_original() -> None:
    """MuJoCo C, two worlds: world 1 starts in the mirror of world 0's (asymmetric) pose and gets the mirror of its
    actions; for 0.2 s (the landing included) its attitude and joints stay the mirror of world 0's. Fed the same actions
    instead, they do not. (Random actions make the motion chaotic: the two drift apart over longer spans from the
    parts of the robot that are not exactly symmetric, e.g. the trunk's COM, 2 mm off the plane.)"""
    from legged_manip.envs.widow_go1_env import WidowGo1Env
    from legged_manip.evaluate.drive import evaluation_env_cfg
    from legged_manip.tasks.widow_go1 import widow_go1_env_cfg

    base = widow_go1_env_cfg(num_envs=2)
    base = dataclasses.replace(base, sim=dataclasses.replace(base.sim, backend="mujoco", num_workers=1,
                                                             terrain=TerrainCfg(kind="flat")))
    cfg = evaluation_env_cfg(base, num_envs=2, device="cpu", seed=0, randomize_dynamics=False)
    proprio = [LAYOUTS.policy.slice(b) for b in ("base_roll_pitch", "joint_pos")]

    def gap(mirror_actions: bool) -> float:
        env = WidowGo1Env(cfg)
        mirror = env.mirror
        g = torch.Generator().manual_seed(3)
        joint_mirror = SignedPermutation.of(ROBOT.joint_mirror())
        offset = 0.15 * torch.randn(ROBOT.num_joints, generator=g)
        offset[ROBOT.finger_slice] = 0.0
        q0 = env.default_joint_pos + offset
        q = torch.stack((q0, env.default_joint_pos + joint_mirror(offset)))
        pose = torch.tensor([[0.0, 0.0, 0.40, 0.0, 0.0, 0.0, 1.0]]).repeat(2, 1)
        env.sim.reset_worlds(torch.ones(2, dtype=torch.bool), pose, torch.zeros(2, 6), q, torch.zeros(2, 20))
        worst = 0.0
        for _ in range(10):
            a = 0.3 * torch.randn(ROBOT.num_actuated, generator=g)
            actions = torch.stack((a, mirror.actions(a) if mirror_actions else a))
            obs, *_ = env.step(actions)
            s = obs["policy"]
            diff = mirror.policy(s[0:1]) - s[1:2]
            worst = max(worst, max(float(diff[0, sl].abs().max()) for sl in proprio))
        env.close()
        return worst

    mirrored, same = gap(True), gap(False)
    print(f"mirrored actions: {mirrored:.3g}, the same actions: {same:.3g}")
    assert mirrored < 0.02, f"the mirrored world drifts from the mirror image by {mirrored:.3g}"
    assert same > 10 * mirrored, f"same actions: {same:.3g}, mirrored: {mirrored:.3g}"
