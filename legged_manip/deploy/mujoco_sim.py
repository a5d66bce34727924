"""The robot in plain MuJoCo (the C library, on the CPU): a second simulator for sim-to-sim.

:func:`build_model` compiles the robot description's URDF with MuJoCo's own URDF parser and adds what the Newton
simulator (``legged_manip.sim.simulator``) adds to the same file:

- a free joint on the base body, placed ``MujocoSimCfg.base_height`` above a ground plane;
- fixed joints collapsed (``compiler.fusestatic``: feet into calves, the arm's base link into the trunk, the
  gripper's frame links into ``gripper_link``), as Newton's ``collapse_fixed_joints``; visual geoms discarded;
- self collisions between every pair of bodies but a parent and its child (MuJoCo's default filter; the same pairs
  Newton's converted model keeps);
- contacts active from zero distance on (``margin`` 0, as Newton passes its contacts to MuJoCo-Warp) and, beyond
  that, listed inactive up to ``contact_gap`` (``gap`` = half of it per geom: MuJoCo 3.17 adds the two geoms'
  margins and gaps of a pair), pyramidal cone, ``implicitfast`` integrator, friction ``friction`` with the robot's
  geoms winning the priority over the ground;
- armature on the leg and arm joints, and a stiff position servo (kp, kv, clipped to the finger effort) on each
  finger;
- sites at the end effector and at the foot centres.

:class:`MujocoRobot` steps it like ``WidowGo1Env.step`` does the Newton model: the policy's actions are delayed by
``action_delay`` policy steps, joint targets = default + action scale x action, and each of the ``substeps``
physics steps of ``physics_dt`` applies the explicit PD torque ``clip(Kp (q_target - q) - Kd qd, +-effort)`` as a
generalized force. :meth:`MujocoRobot.read_robot` gives the readings the Newton sim2sim's ``read_robot`` gives
(:class:`~legged_manip.deploy.runtime.RobotObservation`). The URDF of this project is primitive-only (boxes,
cylinders, spheres; no mesh files), so nothing else has to be found on disk.

Imports mujoco, numpy and torch (``legged_manip.math_utils`` for the rotations); not the Newton simulator.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np
import torch

from legged_manip import math_utils as mu
from legged_manip.deploy.runtime import RobotObservation
from legged_manip.robot import RobotDescription

ROOT_JOINT = "root"
"""Name of the free joint added to the base body."""
GROUND = "ground"
"""Name of the ground plane geom."""
EE_SITE = "ee"
"""Name of the site at the end-effector frame (``RobotDescription.ee_body``)."""


def _check_range(name: str, value: float, low: float, high: float, *, low_open: bool = False) -> None:
    """Raise ValueError naming ``MujocoSimCfg.<name>`` when ``value`` is not a finite number in the range."""
    ok = math.isfinite(value) and (low < value if low_open else low <= value) and value <= high
    if not ok:
        raise ValueError(f"MujocoSimCfg.{name}: {value!r} is outside {'(' if low_open else '['}{low}, {high}]")


@dataclass(kw_only=True, frozen=True)
class MujocoSimCfg:
    """The MuJoCo model's timing, actuation, contacts and start pose (defaults: the Newton task's)."""

    physics_dt: float = 0.005
    """Physics step [s] (200 Hz, ``sim.physics_dt``)."""
    substeps: int = 4
    """Physics steps per policy step (``sim.substeps``; 4 x 5 ms = the 20 ms policy step)."""
    action_delay: int = 2
    """Policy steps between a policy output and the step it is applied in (``control.action_delay``)."""
    action_scale: tuple[float, ...] = ()
    """Joint-target offset per unit action [rad], one per actuated joint in policy order (``control.action_scale``);
    empty: 0.45 on every leg joint and (2.1, 1.0, 1.0, 2.1, 1.7, 2.1) on the arm, the task's default."""
    leg_kp: float = 50.0
    """Leg PD stiffness [N·m/rad] (``sim.pd.leg_kp``)."""
    leg_kd: float = 1.0
    """Leg PD damping [N·m·s/rad]."""
    arm_kp: float = 5.0
    """Arm PD stiffness [N·m/rad]."""
    arm_kd: float = 0.5
    """Arm PD damping [N·m·s/rad]."""
    finger_kp: float = 200.0
    """Finger servo stiffness [N/m]."""
    finger_kd: float = 5.0
    """Finger servo damping [N·s/m]."""
    finger_opening: float = 0.037
    """Commanded left finger slide [m]; the right one is mirrored."""
    armature_leg: float = 0.01
    """Reflected rotor inertia of each leg joint [kg·m²]."""
    armature_arm: float = 0.01
    """Reflected rotor inertia of each arm joint [kg·m²]."""
    friction: float = 1.0
    """Sliding friction coefficient of every contact (``sim.terrain.friction``; randomization off)."""
    contact_gap: float = 0.005
    """Contact detection distance [m] (``sim.contact.gap``); contacts push only from zero distance on, so this changes
    which inactive contacts are listed, not the dynamics."""
    foot_contact_threshold: float = 1.5
    """A foot is in contact when the norm of its contact force exceeds this [N] (``sim.contact``)."""
    base_height: float = 0.33
    """Start height of the base above the ground [m] (``reset.base_height``), at the default pose, at rest."""

    def __post_init__(self) -> None:
        """Validate every field (ValueError naming ``MujocoSimCfg.<field>`` and its allowed range)."""
        _check_range("physics_dt", self.physics_dt, 0.0, 0.05, low_open=True)
        if not (isinstance(self.substeps, int) and 1 <= self.substeps <= 100):
            raise ValueError(f"MujocoSimCfg.substeps: {self.substeps!r} is not an integer in [1, 100]")
        if not (isinstance(self.action_delay, int) and 0 <= self.action_delay <= 100):
            raise ValueError(f"MujocoSimCfg.action_delay: {self.action_delay!r} is not an integer in [0, 100]")
        object.__setattr__(self, "action_scale", tuple(float(v) for v in self.action_scale))
        for i, value in enumerate(self.action_scale):
            _check_range(f"action_scale[{i}]", value, 0.0, 10.0)
        for name in ("leg_kp", "leg_kd", "arm_kp", "arm_kd", "finger_kp", "finger_kd", "armature_leg",
                     "armature_arm"):
            _check_range(name, getattr(self, name), 0.0, 1e4)
        _check_range("finger_opening", self.finger_opening, 0.0, 1.0)
        _check_range("friction", self.friction, 0.0, 10.0)
        _check_range("contact_gap", self.contact_gap, 0.0, 0.2)
        _check_range("foot_contact_threshold", self.foot_contact_threshold, 0.0, 1e4)
        _check_range("base_height", self.base_height, 0.0, 10.0, low_open=True)

    @property
    def policy_dt(self) -> float:
        """Policy step [s] = physics_dt x substeps."""
        return self.physics_dt * self.substeps

    @classmethod
    def from_env_cfg(cls, env_cfg: Any) -> MujocoSimCfg:
        """The settings of a task's env config (``legged_manip.envs.config.EnvCfg``, e.g. a run's)."""
        sim, pd = env_cfg.sim, env_cfg.sim.resolved_pd
        return cls(physics_dt=sim.physics_dt, substeps=sim.substeps, action_delay=env_cfg.control.action_delay,
                   action_scale=tuple(env_cfg.control.action_scale), leg_kp=pd.leg_kp, leg_kd=pd.leg_kd,
                   arm_kp=pd.arm_kp, arm_kd=pd.arm_kd, finger_kp=pd.finger_kp, finger_kd=pd.finger_kd,
                   finger_opening=pd.finger_opening, armature_leg=pd.armature_leg, armature_arm=pd.armature_arm,
                   friction=sim.terrain.friction, contact_gap=sim.contact.gap,
                   foot_contact_threshold=sim.contact.foot_contact_threshold, base_height=env_cfg.reset.base_height)


DEFAULT_LEG_SCALE = 0.45
"""Leg action scale of the task's default ``ControlCfg`` [rad per unit action]."""
DEFAULT_ARM_SCALE: tuple[float, ...] = (2.1, 1.0, 1.0, 2.1, 1.7, 2.1)
"""Arm action scale of the task's default ``ControlCfg`` (the WidowX's six joints)."""


def action_scale_of(robot: RobotDescription, cfg: MujocoSimCfg) -> np.ndarray:
    """The (num_actuated,) action scale of ``cfg`` for ``robot`` (the task default when ``cfg`` leaves it empty).

    Raises:
        ValueError: when ``cfg.action_scale`` does not have one value per actuated joint.
    """
    scale = cfg.action_scale or (DEFAULT_LEG_SCALE,) * robot.num_leg_joints + DEFAULT_ARM_SCALE
    if len(scale) != robot.num_actuated:
        raise ValueError(f"MujocoSimCfg.action_scale: {len(scale)} values; robot {robot.name!r} has "
                         f"{robot.num_actuated} actuated joints, one value each")
    return np.asarray(scale, dtype=np.float64)


def build_spec(robot: RobotDescription, cfg: MujocoSimCfg) -> mujoco.MjSpec:
    """The MuJoCo model specification of ``robot`` (see the module docstring for what is added to its URDF).

    Raises:
        ValueError: when the URDF lacks a body or joint the description names, or a foot has no single collision
            sphere.
    """
    spec = mujoco.MjSpec.from_file(str(robot.urdf_path))
    spec.compiler.fusestatic = True  # Newton: collapse_fixed_joints
    spec.compiler.discardvisual = True
    spec.option.timestep = cfg.physics_dt
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_PYRAMIDAL
    names = {b.name for b in spec.bodies}
    for body in (robot.base_body, robot.ee_body, robot.gripper_body, *robot.foot_bodies, *robot.calf_bodies):
        if body not in names:
            raise ValueError(f"{robot.urdf_path}: no link {body!r} (robot {robot.name!r})")
    joints = {j.name for j in spec.joints}
    missing = [j for j in robot.all_joints if j not in joints]
    if missing:
        raise ValueError(f"{robot.urdf_path}: no joints {missing} (robot {robot.name!r})")

    base = spec.body(robot.base_body)
    base.add_freejoint(name=ROOT_JOINT)
    base.pos = [0.0, 0.0, cfg.base_height]
    base.quat = [1.0, 0.0, 0.0, 0.0]
    # Foot spheres named after their foot links (they survive the fusion into the calves), and sites
    for foot in robot.foot_bodies:
        spheres = [g for g in spec.body(foot).geoms if g.type == mujoco.mjtGeom.mjGEOM_SPHERE]
        if len(spheres) != 1:
            raise ValueError(f"{robot.urdf_path}: link {foot!r} has {len(spheres)} collision spheres, expected 1")
        spheres[0].name = foot
        spec.body(foot).add_site(name=foot)
    spec.body(robot.ee_body).add_site(name=EE_SITE)

    friction = [cfg.friction, 0.005, 0.0001]  # torsional and rolling: MuJoCo's defaults (condim 3 uses neither)
    gap = 0.5 * cfg.contact_gap  # a pair's gap is the sum of its geoms'
    for geom in spec.geoms:
        geom.margin, geom.gap = 0.0, gap
        geom.priority = 1  # the robot's friction wins over the ground's
        geom.friction = friction
    spec.worldbody.add_geom(name=GROUND, type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0.0, 0.0, 1.0],
                            friction=friction, margin=0.0, gap=gap, priority=0)

    for name in robot.leg_joints:
        spec.joint(name).armature = cfg.armature_leg
    for name in robot.arm_joints:
        spec.joint(name).armature = cfg.armature_arm
    for name in robot.finger_joints:
        effort = robot.effort_limits[name]
        joint = spec.joint(name)
        joint.actfrcrange = [-effort, effort]
        joint.actfrclimited = mujoco.mjtLimited.mjLIMITED_TRUE
        actuator = spec.add_actuator(name=name, target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        actuator.set_to_position(kp=cfg.finger_kp, kv=cfg.finger_kd)
    return spec


def build_model(robot: RobotDescription, cfg: MujocoSimCfg) -> mujoco.MjModel:
    """The compiled MuJoCo model of ``robot`` (:func:`build_spec`)."""
    return build_spec(robot, cfg).compile()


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


__all__ = ["MujocoRobot", "MujocoSimCfg", "build_model", "build_spec"]
