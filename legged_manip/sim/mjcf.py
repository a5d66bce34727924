"""The robot as a MuJoCo model (the C library's): the one MJCF of both MuJoCo users of this project.

:func:`build_spec` compiles the robot description's URDF with MuJoCo's own URDF parser and adds what the Newton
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
- the joint limits of :data:`JOINT_LIMIT_SOLREF` and :data:`JOINT_LIMIT_SOLIMP` on every joint (Newton's model gets the
  same), armature on the leg and arm joints, and a stiff position servo (kp, kv, clipped to the finger effort) on each
  finger;
- sites at the end effector and at the foot centres.

Its users: the sim-to-sim robot (:class:`legged_manip.sim2sim.mujoco_robot.MujocoRobot`) and the ``mujoco`` simulation
backend (:mod:`legged_manip.sim.mujoco_backend`, which adds its PD actuators, foot sensors and ground). The URDF of
this project is primitive-only (boxes, cylinders, spheres; no mesh files), so nothing else has to be found on disk.
Imports mujoco and numpy; not the Newton simulator.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from legged_manip.robot import RobotDescription

ROOT_JOINT = "root"
"""Name of the free joint added to the base body."""
GROUND = "ground"
"""Name of the ground plane geom."""
EE_SITE = "ee"
"""Name of the site at the end-effector frame (``RobotDescription.ee_body``)."""
JOINT_LIMIT_SOLREF = (0.02, 1.0)
"""The joint-limit constraint of both backends, MuJoCo's (time constant [s], damping ratio): MuJoCo's default, a
stiff, critically damped limit, the nearest of its soft constraints to the hard PhysX limits the authors trained with
(``docs/fidelity.md``). Set explicitly on every joint here and in the Newton simulator's MuJoCo-Warp model."""
JOINT_LIMIT_SOLIMP = (0.9, 0.95, 0.001, 0.5, 2.0)
"""The joint-limit impedance of both backends (MuJoCo's default ``solimp``)."""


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
    spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_MULTICCD  # one contact per convex pair, as Newton's model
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

    for name in robot.all_joints:
        spec.joint(name).solref_limit = list(JOINT_LIMIT_SOLREF)
        spec.joint(name).solimp_limit = list(JOINT_LIMIT_SOLIMP)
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


__all__ = ["EE_SITE", "GROUND", "JOINT_LIMIT_SOLIMP", "JOINT_LIMIT_SOLREF", "ROOT_JOINT", "MujocoSimCfg",
           "action_scale_of", "build_model", "build_spec"]
