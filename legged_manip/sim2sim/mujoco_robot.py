"""The robot in plain MuJoCo (the C library, on the CPU): a second simulator for sim-to-sim.

The model is :func:`legged_manip.sim.mjcf.build_spec`'s (the module docstring there says what it adds to the
robot's URDF). :class:`MujocoRobot` steps it like ``WidowGo1Env.step`` does the Newton model: the policy's actions
are delayed by ``action_delay`` policy steps, joint targets = default + action scale x action, and each of the
``substeps`` physics steps of ``physics_dt`` applies the explicit PD torque ``clip(Kp (q_target - q) - Kd qd,
+-effort)`` as a generalized force. :meth:`MujocoRobot.read_robot` gives the readings the Newton sim2sim's
``read_robot`` gives (:class:`~legged_manip.deploy.runtime.RobotObservation`).

Imports mujoco, numpy and torch (``legged_manip.math_utils`` for the rotations); not the Newton simulator.
"""

from __future__ import annotations

import mujoco
import numpy as np
import torch

from legged_manip import math_utils as mu
from legged_manip.deploy.runtime import RobotObservation
from legged_manip.robot import RobotDescription
from legged_manip.sim.mjcf import (
    EE_SITE,
    GROUND,
    ROOT_JOINT,
    MujocoSimCfg,
    action_scale_of,
    build_model,
    build_spec,
)


class MujocoRobot:
    """One robot on flat ground in MuJoCo, stepped at the policy rate like the Newton task env.

    Usage: :meth:`reset`, then each policy step :meth:`read_robot` (the sensors), the policy, and :meth:`step` with
    its action (unscaled, policy order). :attr:`base_lin_vel_b`, :attr:`base_ang_vel_b`, :meth:`ee_pos` and the
    other properties read the state.
    """

    def __init__(self, robot: RobotDescription, cfg: MujocoSimCfg | None = None) -> None:
        """Build the model of ``robot`` with ``cfg`` (default: the task's settings) and reset it."""
        self.robot = robot
        self.cfg = cfg = cfg or MujocoSimCfg(finger_opening=robot.finger_open)
        self.model = build_model(robot, cfg)
        self.data = mujoco.MjData(self.model)
        m = self.model
        jid = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name) for name in robot.all_joints]
        self.qpos_index = np.asarray([m.jnt_qposadr[j] for j in jid])
        """Index in ``qpos`` of every joint, policy order (fingers last)."""
        self.dof_index = np.asarray([m.jnt_dofadr[j] for j in jid])
        """Index in ``qvel`` (and ``qfrc_applied``) of every joint, policy order."""
        root = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, ROOT_JOINT)
        self._root_q, self._root_v = int(m.jnt_qposadr[root]), int(m.jnt_dofadr[root])
        self.base_id = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, robot.base_body)
        self.gripper_id = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, robot.gripper_body)
        self.ee_site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, EE_SITE)
        self.foot_geoms = np.asarray([mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f) for f in robot.foot_bodies])
        self.foot_sites = np.asarray([mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, f) for f in robot.foot_bodies])
        self.ground_geom = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, GROUND)
        na = robot.num_actuated
        self.kp = np.asarray([cfg.leg_kp] * robot.num_leg_joints + [cfg.arm_kp] * robot.num_arm_joints)
        self.kd = np.asarray([cfg.leg_kd] * robot.num_leg_joints + [cfg.arm_kd] * robot.num_arm_joints)
        self.effort = np.asarray([robot.effort_limits[j] for j in robot.actuated_joints], dtype=np.float64)
        self.default_q = np.asarray(robot.default_actuated_pos, dtype=np.float64)
        self.action_scale = action_scale_of(robot, cfg)
        self.default_joint_pos = np.concatenate((self.default_q, [cfg.finger_opening, -cfg.finger_opening]))
        """(num_joints,) the start pose of every joint, policy order: the default pose, fingers at the opening."""
        self.action_buffer = np.zeros((cfg.action_delay + 1, na))
        """Delay line of the actions, newest first."""
        self.q_target = self.default_q.copy()
        """(num_actuated,) joint targets of the current policy step [rad]."""
        self.torques = np.zeros(na)
        """(num_actuated,) PD torques of the last physics step [N·m]."""
        self.total_mass = float(m.body_mass.sum())
        """Mass of the whole robot [kg]."""
        self.reset()

    @property
    def dt(self) -> float:
        """Policy step [s]."""
        return self.cfg.policy_dt

    def reset(self) -> None:
        """Base ``cfg.base_height`` above the origin, level, at rest; joints at the default pose; no queued action."""
        d = self.data
        mujoco.mj_resetData(self.model, d)
        d.qpos[self._root_q:self._root_q + 3] = (0.0, 0.0, self.cfg.base_height)
        d.qpos[self._root_q + 3:self._root_q + 7] = (1.0, 0.0, 0.0, 0.0)
        d.qpos[self.qpos_index] = self.default_joint_pos
        finger = self.robot.finger_slice
        d.ctrl[:] = self.default_joint_pos[finger]
        self.action_buffer[:] = 0.0
        self.q_target = self.default_q.copy()
        self.torques[:] = 0.0
        mujoco.mj_forward(self.model, d)

    def step(self, action: np.ndarray) -> None:
        """One policy step: queue ``action`` (num_actuated,), unscaled, policy order; apply the one ``action_delay``
        steps old as joint targets; run ``substeps`` physics steps of explicit PD."""
        action = np.nan_to_num(np.asarray(action, dtype=np.float64).reshape(-1), nan=0.0, posinf=0.0, neginf=0.0)
        if action.size != self.robot.num_actuated:
            raise ValueError(f"action: {action.size} values, expected {self.robot.num_actuated}")
        self.action_buffer = np.roll(self.action_buffer, 1, axis=0)
        self.action_buffer[0] = action
        self.q_target = self.default_q + self.action_scale * self.action_buffer[-1]
        m, d = self.model, self.data
        actuated = slice(0, self.robot.num_actuated)
        q_index, v_index = self.qpos_index[actuated], self.dof_index[actuated]
        for _ in range(self.cfg.substeps):
            tau = self.kp * (self.q_target - d.qpos[q_index]) - self.kd * d.qvel[v_index]
            self.torques = np.clip(tau, -self.effort, self.effort)
            d.qfrc_applied[v_index] = self.torques
            mujoco.mj_step(m, d)

    # -- state ------------------------------------------------------------------------------------------------------
    @property
    def base_pos(self) -> np.ndarray:
        """(3,) base origin [m], world frame."""
        return self.data.qpos[self._root_q:self._root_q + 3].copy()

    @property
    def base_quat(self) -> np.ndarray:
        """(4,) base orientation, quaternion xyzw (the project's order; MuJoCo stores wxyz)."""
        w, x, y, z = self.data.qpos[self._root_q + 3:self._root_q + 7]
        return np.array([x, y, z, w])

    @property
    def base_lin_vel_b(self) -> np.ndarray:
        """(3,) velocity of the base origin [m/s] in the base frame (MuJoCo's free joint: world frame)."""
        v_w = torch.as_tensor(self.data.qvel[self._root_v:self._root_v + 3].copy())
        return mu.quat_rotate_inverse(torch.as_tensor(self.base_quat), v_w).numpy()

    @property
    def base_ang_vel_b(self) -> np.ndarray:
        """(3,) base angular velocity [rad/s] in the base frame (MuJoCo's free joint stores it so)."""
        return self.data.qvel[self._root_v + 3:self._root_v + 6].copy()

    def roll_pitch_yaw(self) -> tuple[float, float, float]:
        """Base roll, pitch and yaw [rad] (``math_utils.euler_xyz_from_quat``)."""
        roll, pitch, yaw = mu.euler_xyz_from_quat(torch.as_tensor(self.base_quat))
        return float(roll), float(pitch), float(yaw)

    @property
    def joint_pos(self) -> np.ndarray:
        """(num_joints,) joint positions, policy order (actuated [rad], then the finger slides [m])."""
        return self.data.qpos[self.qpos_index].copy()

    @property
    def joint_vel(self) -> np.ndarray:
        """(num_joints,) joint velocities, policy order."""
        return self.data.qvel[self.dof_index].copy()

    def ee_pos(self) -> np.ndarray:
        """(3,) end-effector position [m], world frame: the gripper body's origin plus the description's offset
        (as the Newton simulator computes it)."""
        rot = self.data.xmat[self.gripper_id].reshape(3, 3)
        return self.data.xpos[self.gripper_id] + rot @ np.asarray(self.robot.ee_offset_in_gripper)

    def foot_forces(self) -> np.ndarray:
        """(num_legs, 3) total contact force on each foot sphere [N], world frame, after the last physics step."""
        m, d = self.model, self.data
        forces = np.zeros((self.robot.num_legs, 3))
        wrench = np.zeros(6)
        for i in range(d.ncon):
            contact = d.contact[i]
            for leg, geom in enumerate(self.foot_geoms):
                if geom not in (contact.geom1, contact.geom2):
                    continue
                mujoco.mj_contactForce(m, d, i, wrench)
                # contact frame rows: normal (geom1 -> geom2), then the tangents; the force acts on geom2
                force_w = contact.frame.reshape(3, 3).T @ wrench[:3]
                forces[leg] += force_w if geom == contact.geom2 else -force_w
        return forces

    def foot_contacts(self) -> np.ndarray:
        """(num_legs,) 1.0 where the norm of the foot's contact force exceeds ``foot_contact_threshold``, else 0."""
        return (np.linalg.norm(self.foot_forces(), axis=-1) > self.cfg.foot_contact_threshold).astype(np.float32)

    def read_robot(self, vel_commands: np.ndarray, ee_goal_sphere: np.ndarray) -> RobotObservation:
        """The robot's sensor readings and the commands, as the Newton sim2sim's ``read_robot`` gives them."""
        roll, pitch, _ = self.roll_pitch_yaw()
        return RobotObservation(
            base_roll_pitch=np.array([roll, pitch]), base_ang_vel=self.base_ang_vel_b, joint_pos=self.joint_pos,
            joint_vel=self.joint_vel, foot_contacts=self.foot_contacts(), vel_commands=vel_commands,
            ee_goal_sphere=ee_goal_sphere, robot=self.robot)

    def ee_goal_error(self, goal_sphere: np.ndarray, frame_height: float) -> float:
        """Cartesian distance [m] between the EE and the goal ``goal_sphere`` (l, p, y) of the goal frame (origin
        at the base's x, y and the world height ``frame_height``, turned by the base yaw)."""
        _, _, yaw = self.roll_pitch_yaw()
        ee_local = mu.world_to_goal_frame(torch.as_tensor(self.ee_pos()), torch.as_tensor(self.base_pos),
                                          torch.tensor(yaw, dtype=torch.float64), frame_height)
        goal = mu.sphere_to_cart(torch.as_tensor(np.asarray(goal_sphere, dtype=np.float64)))
        return float(torch.linalg.vector_norm(ee_local - goal))


__all__ = ["EE_SITE", "GROUND", "ROOT_JOINT", "MujocoRobot", "MujocoSimCfg", "action_scale_of", "build_model",
           "build_spec"]
