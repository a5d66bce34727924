"""N worlds of the robot in MuJoCo C, stepped on the CPU's cores: the ``mujoco`` backend (``--env.sim.backend mujoco``).

The same task runs on it as on Newton (:class:`~legged_manip.sim.simulator.WidowGo1Sim`): :class:`MujocoWorlds` fills
the buffers :class:`~legged_manip.sim.views.StateViews` reads, so nothing in the env, the tasks or the learner knows
which backend steps the worlds. On a machine without a GPU it is several times faster than Newton on Warp's CPU
device (7-11x on two cores), whose step is bound by kernel launches (``python -m legged_manip.bench.physics
--backend mujoco``).

The model is the sim-to-sim one (:func:`legged_manip.sim.mjcf.build_spec`: the robot description's URDF,
fused fixed joints, self collisions, the contact gap, the robot's friction winning over the ground's), with:

- the explicit PD ``tau = clip(Kp (q_target - q) - Kd qd, +-effort)`` of every leg and arm joint as a MuJoCo position
  actuator (``kp``, ``kv``, ``forcerange``) whose control is the joint target, and MuJoCo's semi-implicit Euler
  integrator, which (unlike ``implicitfast``) treats actuator damping explicitly: the force law and its timing are
  the Newton simulator's, recomputed at every physics step from the fresh state, with no Python in the substep loop;
- the finger servo as a position actuator (``kp``) plus joint damping (``kd``), which Euler integrates implicitly, as
  ``implicitfast`` does the servo's damping in Newton's MuJoCo-Warp;
- the ground of ``cfg.terrain``: a plane, or the heightfield of :func:`~legged_manip.sim.terrain.fractal_heights`;
- a contact sensor on each foot sphere (the net contact force on it, world frame).

One ``MjModel`` per world (so friction and the body randomization can differ per world), one ``MjData`` each; the
worlds are cut into ``num_workers`` contiguous chunks, each stepped by a worker process of its own
(:mod:`legged_manip.sim.mujoco_chunks`: MuJoCo's bindings keep the GIL in ``mj_step``, so threads would step one
world at a time). After the ``substeps`` physics steps the kinematics are brought up to the new state (MuJoCo leaves
them at the start of the last step), which also gives the foot velocities before the last step for the emulated foot
force sensor; the views are computed from the copied arrays of all worlds in one batch.

A world whose physics MuJoCo found unstable (a bad position, velocity or acceleration, after which MuJoCo resets that
world's data itself)
reads NaN in its root state for the step, so the env's non-finite check resets, counts and logs it as on Newton.
"""

from __future__ import annotations

import copy
import os
from collections.abc import Sequence

import mujoco
import numpy as np
import torch

from legged_manip.robot import RobotDescription
from legged_manip.sim.config import SimCfg
from legged_manip.sim.inertia import add_point_masses
from legged_manip.sim.mjcf import GROUND, MujocoSimCfg, build_spec
from legged_manip.sim.mujoco_chunks import ChunkIO, WorldChunks, raw_shapes, shared_array
from legged_manip.sim.terrain import TerrainSampler, fractal_heights
from legged_manip.sim.views import ROOT_COORDS, ROOT_DOFS, BodyIndices, StateViews

HFIELD = "terrain"
"""Name of the heightfield asset of rough ground."""
HFIELD_BASE = 0.2
"""Thickness [m] of the heightfield's base below its lowest point."""
_XYZW = [1, 2, 3, 0]
"""MuJoCo's quaternion (wxyz) to the project's order (xyzw)."""
_WXYZ = [3, 0, 1, 2]
"""The project's quaternion (xyzw) to MuJoCo's (wxyz)."""


def build_world_spec(cfg: SimCfg, robot: RobotDescription, heights: np.ndarray | None = None) -> mujoco.MjSpec:
    """The MuJoCo model specification of one world of ``cfg`` (see the module docstring); ``heights``: the ground's
    grid when the caller has it already (default: :func:`~legged_manip.sim.terrain.fractal_heights` of
    ``cfg.terrain``)."""
    pd = cfg.pd.resolved(robot)
    spec = build_spec(robot, MujocoSimCfg(
        physics_dt=cfg.physics_dt, substeps=cfg.substeps, leg_kp=pd.leg_kp, leg_kd=pd.leg_kd, arm_kp=pd.arm_kp,
        arm_kd=pd.arm_kd, finger_kp=pd.finger_kp, finger_kd=pd.finger_kd, finger_opening=pd.finger_opening,
        armature_leg=pd.armature_leg, armature_arm=pd.armature_arm, friction=cfg.terrain.friction,
        contact_gap=cfg.contact.gap, foot_contact_threshold=cfg.contact.foot_contact_threshold,
        base_height=robot.init_base_height))
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_EULER
    for name in robot.finger_joints:  # stiffness in the actuator, damping in the joint (implicit under Euler)
        spec.actuator(name).set_to_position(kp=pd.finger_kp, kv=0.0)
        spec.joint(name).damping = [pd.finger_kd, 0.0, 0.0]  # linear damping (no polynomial terms)
    gains = {j: (pd.leg_kp, pd.leg_kd) for j in robot.leg_joints}
    gains |= {j: (pd.arm_kp, pd.arm_kd) for j in robot.arm_joints}
    for name in robot.actuated_joints:
        kp, kd = gains[name]
        effort = robot.effort_limits[name]
        actuator = spec.add_actuator(name=name, target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        actuator.set_to_position(kp=kp, kv=kd)
        actuator.forcerange = [-effort, effort]
        actuator.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
    for foot in robot.foot_bodies:  # the net contact force on the foot sphere (data: force; reduce: netforce)
        sensor = spec.add_sensor(name=f"{foot}_contact", type=mujoco.mjtSensor.mjSENS_CONTACT,
                                 objtype=mujoco.mjtObj.mjOBJ_GEOM, objname=foot)
        sensor.intprm[0], sensor.intprm[1], sensor.intprm[2] = 2, 3, 1
    if cfg.terrain.kind != "flat":
        heights = np.asarray(fractal_heights(cfg.terrain) if heights is None else heights, dtype=np.float64)
        low, high = float(heights.min()), float(heights.max())
        span = max(high - low, 1e-6)
        nrow, ncol = heights.shape  # rows along y from -y, columns along x from -x: MuJoCo's layout too
        spec.add_hfield(name=HFIELD, size=[0.5 * cfg.terrain.size[0], 0.5 * cfg.terrain.size[1], span, HFIELD_BASE],
                        nrow=nrow, ncol=ncol, userdata=((heights - low) / span).reshape(-1).tolist())
        ground = spec.geom(GROUND)
        ground.type = mujoco.mjtGeom.mjGEOM_HFIELD
        ground.hfieldname = HFIELD
        ground.pos = [0.0, 0.0, low]
    return spec


class MujocoWorlds(StateViews):
    """N worlds of the legged manipulator in MuJoCo C, with the interface of the Newton simulator.

    Usage: write joint targets into :attr:`q_target` (policy order), call :meth:`step`, read the torch views of
    :class:`~legged_manip.sim.views.StateViews`; :meth:`reset_worlds`, :meth:`set_friction`,
    :meth:`set_body_randomization`, :meth:`set_root_velocity_xy` and :meth:`set_finger_opening` as on Newton.
    """

    def __init__(self, cfg: SimCfg, robot: RobotDescription | None = None) -> None:
        """Build one model and one data of ``robot`` (default: the one ``cfg.robot`` names) per world, at rest in the
        default pose, and start the worker processes; raises ValueError when ``cfg.device`` is not ``cpu``."""
        if cfg.device != "cpu":
            raise ValueError(f"sim.device: {cfg.device!r}; the 'mujoco' backend runs on the CPU ('cpu')")
        self.cfg = cfg
        self.num_envs = n = cfg.num_envs
        self.device = torch.device("cpu")
        self.robot = r = cfg.description if robot is None else robot
        """The robot description every world is built from."""
        self.pd = cfg.pd.resolved(r)
        """The joint PD: ``cfg.pd`` with this robot's values where it leaves them ``None``."""
        self.num_actuated, self.num_joints = r.num_actuated, r.num_joints
        heights = None if cfg.terrain.kind == "flat" else fractal_heights(cfg.terrain)
        base = build_world_spec(cfg, r, heights).compile()
        self._nominal_model = copy.copy(base)
        self._models = [base] + [copy.copy(base) for _ in range(n - 1)]
        """One model per world, in this process (the workers hold their own copies, kept equal)."""
        self._index_model(base)
        self._build_buffers(base)
        workers = cfg.num_workers or len(os.sched_getaffinity(0))
        self._chunks = WorldChunks(self._models, self._io, min(workers, n), timeout_s=cfg.worker_timeout_s)
        self.num_workers = self._chunks.workers
        """Processes stepping the worlds (1: this one)."""
        if heights is None:
            self.terrain = TerrainSampler.flat(self.device)
        else:
            self.terrain = TerrainSampler(torch.as_tensor(heights), (0.5 * cfg.terrain.size[0],
                                                                     0.5 * cfg.terrain.size[1]))
        start = torch.tensor([0.0, 0.0, r.init_base_height, 0.0, 0.0, 0.0, 1.0]).repeat(n, 1)
        self.reset_worlds(torch.ones(n, dtype=torch.bool), start,
                          torch.zeros(n, ROOT_DOFS), self._default_joint_pos.expand(n, -1),
                          torch.zeros(n, self.num_joints))

    # ------------------------------------------------------------------------------------------------------------
    # Construction
    # ------------------------------------------------------------------------------------------------------------
    def _index_model(self, m: mujoco.MjModel) -> None:
        r = self.robot

        def ids(kind: mujoco.mjtObj, names: Sequence[str]) -> np.ndarray:
            found = [mujoco.mj_name2id(m, kind, name) for name in names]
            if min(found) < 0:
                raise RuntimeError(f"the MuJoCo model lacks one of {list(names)}")
            return np.asarray(found)

        joints = ids(mujoco.mjtObj.mjOBJ_JOINT, r.all_joints)
        self._qpos_idx = m.jnt_qposadr[joints]
        self._dof_idx = m.jnt_dofadr[joints]
        self._act_idx = ids(mujoco.mjtObj.mjOBJ_ACTUATOR, r.actuated_joints)
        self._finger_act_idx = ids(mujoco.mjtObj.mjOBJ_ACTUATOR, r.finger_joints)
        sensors = ids(mujoco.mjtObj.mjOBJ_SENSOR, [f"{foot}_contact" for foot in r.foot_bodies])
        self._sensor_idx = np.concatenate([np.arange(m.sensor_adr[s], m.sensor_adr[s] + 3) for s in sensors])
        self._foot_sites = ids(mujoco.mjtObj.mjOBJ_SITE, r.foot_bodies)
        ground = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, GROUND)
        self._ground_geom = ground
        self._foot_geoms = {int(g) for g in ids(mujoco.mjtObj.mjOBJ_GEOM, r.foot_bodies)}  # the foot spheres
        self._robot_geoms = np.asarray([g for g in range(m.ngeom) if g != ground])
        # Bodies of one world: every body but MuJoCo's world body (index 0), in MuJoCo's (the URDF's) order.
        self.body_names = tuple(mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b) for b in range(1, m.nbody))
        body = {name: i for i, name in enumerate(self.body_names)}
        self.body_idx = BodyIndices(base=body[r.base_body], calves=tuple(body[c] for c in r.calf_bodies),
                                    gripper=body[r.gripper_body])
        self._calf_bodies = np.asarray(self.body_idx.calves) + 1  # MuJoCo body ids
        self._trunk = self.body_idx.base + 1
        self._randomized_bodies = np.asarray([self._trunk, self.body_idx.gripper + 1])
        parents = m.body_parentid[1:] - 1
        self.link_pairs = [(int(p), c) for c, p in enumerate(parents) if p >= 0]
        """Parent-child body pairs of one world (indices in :attr:`body_names`), for drawing the robot."""
        root = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, "root")
        if m.jnt_qposadr[root] != 0 or m.jnt_dofadr[root] != 0:
            raise RuntimeError("the free root joint must come first in qpos and qvel")
        self._qpos0 = m.qpos0.copy()
        self.total_mass = float(m.body_mass.sum())
        self._mass_nominal = m.body_mass.copy()
        self._com_nominal = m.body_ipos.copy()
        rot = _quat_wxyz_to_mats(np.asarray(m.body_iquat))
        self._inertia_nominal = rot @ (m.body_inertia[:, :, None] * np.swapaxes(rot, 1, 2))
        self._root_ids = m.body_rootid.copy()

    def _build_buffers(self, m: mujoco.MjModel) -> None:
        n, r, nb = self.num_envs, self.robot, m.nbody - 1
        self._joint_q = torch.zeros(n, ROOT_COORDS + r.num_joints)
        self._joint_qd = torch.zeros(n, ROOT_DOFS + r.num_joints)
        self._body_q = torch.zeros(n, nb, 7)
        self._body_qd = torch.zeros(n, nb, 6)
        self._body_com = torch.as_tensor(m.body_ipos[1:], dtype=torch.float32).repeat(n, 1, 1).contiguous()
        self._trunk_ipos = np.repeat(m.body_ipos[self._trunk][None], n, axis=0)
        self._foot_force = torch.zeros(n, r.num_legs, 3)
        self._foot_sensor = torch.zeros(n, r.num_legs, 3)
        self.torques = torch.zeros(n, r.num_actuated)
        """(N, 18) PD torques of the last physics substep [N·m], policy order."""
        self.default_q = torch.tensor(r.default_actuated_pos)
        self.q_target = self.default_q.repeat(n, 1).contiguous()
        """(N, 18) joint position targets [rad], policy order. Written by the task each policy step."""
        self._finger_target = torch.tensor([self.pd.finger_opening, -self.pd.finger_opening]).repeat(n, 1)
        self._default_joint_pos = torch.cat((self.default_q, self._finger_target[0]))
        kp = [self.pd.leg_kp] * r.num_leg_joints + [self.pd.arm_kp] * r.num_arm_joints
        kd = [self.pd.leg_kd] * r.num_leg_joints + [self.pd.arm_kd] * r.num_arm_joints
        self.nominal_kp, self.nominal_kd = torch.tensor(kp), torch.tensor(kd)
        self.effort_limit = torch.tensor([r.effort_limits[j] for j in r.actuated_joints])
        self._ee_offset = torch.tensor(r.ee_offset_in_gripper)
        self._foot_offset = torch.tensor(r.foot_offset_in_calf)
        self._calf_idx = torch.tensor(self.body_idx.calves)
        self.unstable_count = torch.zeros((), dtype=torch.long)
        """Worlds MuJoCo found unstable and reset itself (each read NaN for one step; the env resets it)."""
        self.overflow_count = torch.zeros((), dtype=torch.long)
        """Kept for the Newton interface: MuJoCo C sizes its contact buffers per step, none overflows (always 0)."""
        self._io = ChunkIO(raw={k: shared_array((n, *shape)) for k, shape in raw_shapes(m).items()},
                           targets=shared_array((n, r.num_actuated)), fingers=shared_array((n, 2)),
                           unstable=shared_array((n,), np.uint8), act_idx=self._act_idx,
                           finger_act_idx=self._finger_act_idx, substeps=self.cfg.substeps)
        self._raw = self._io.raw
        """Per-world copies of MuJoCo's arrays (float64, shared with the workers): the views are computed from them
        in one batch."""
        self._io.fingers[:] = self._finger_target.numpy()
        # numpy views of the torch buffers
        self._np = {name: getattr(self, name).numpy() for name in (
            "_joint_q", "_joint_qd", "_body_q", "_body_qd", "_foot_force", "_foot_sensor", "torques")}

    # ------------------------------------------------------------------------------------------------------------
    # Stepping and reset
    # ------------------------------------------------------------------------------------------------------------
    def _foot_velocities(self, cvel: np.ndarray, subtree_com: np.ndarray, site_xpos: np.ndarray) -> np.ndarray:
        """(n, L, 3) world velocity of every foot centre (its site) from raw (n, ...) MuJoCo arrays."""
        calves = self._calf_bodies
        twist = cvel[:, calves]  # [angular, linear at the subtree COM of the tree], world frame
        arm = site_xpos[:, self._foot_sites] - subtree_com[:, self._root_ids[calves]]
        return twist[..., 3:] + np.cross(twist[..., :3], arm)

    def _publish(self, rows: np.ndarray | slice, stepped: bool) -> None:
        """Fill the views' rows ``rows`` from the raw buffers (``stepped``: also the contact forces, torques and the
        foot sensor of the step just taken)."""
        raw, b, base, bodies = self._raw, self._np, self.body_idx.base, slice(1, None)
        qpos, qvel, cvel = raw["qpos"][rows], raw["qvel"][rows], raw["cvel"][rows]
        ang = cvel[:, bodies, :3]
        arm = raw["xipos"][rows, bodies] - raw["subtree_com"][rows][:, self._root_ids[bodies]]
        v_com = cvel[:, bodies, 3:] + np.cross(ang, arm)
        q, qd, bq, bqd = b["_joint_q"], b["_joint_qd"], b["_body_q"], b["_body_qd"]
        q[rows, 0:3] = qpos[:, 0:3]
        q[rows, 3:7] = qpos[:, 3:7][:, _XYZW]
        q[rows, ROOT_COORDS:] = qpos[:, self._qpos_idx]
        qd[rows, 0:3] = v_com[:, base]
        qd[rows, 3:6] = ang[:, base]
        qd[rows, ROOT_DOFS:] = qvel[:, self._dof_idx]
        bq[rows, :, 0:3] = raw["xpos"][rows, bodies]
        bq[rows, :, 3:7] = raw["xquat"][rows, bodies][..., _XYZW]
        bqd[rows, :, 0:3] = v_com
        bqd[rows, :, 3:6] = ang
        if not stepped:
            return
        b["_foot_force"][rows] = -raw["sensordata"][rows][:, self._sensor_idx].reshape(-1, self.robot.num_legs, 3)
        b["torques"][rows] = raw["actuator_force"][rows][:, self._act_idx]
        v_before = self._foot_velocities(raw["cvel_pre"][rows], raw["subtree_pre"][rows], raw["site_pre"][rows])
        v_after = self._foot_velocities(cvel, raw["subtree_com"][rows], raw["site_xpos"][rows])
        force_w = self.robot.foot_mass * (v_after - v_before) / self.cfg.physics_dt
        rot = raw["xmat"][rows][:, self._calf_bodies].reshape(-1, self.robot.num_legs, 3, 3)
        b["_foot_sensor"][rows] = np.einsum("nlji,nlj->nli", rot, force_w)  # R^T f: the calf frame

    def step(self) -> None:
        """Advance every world by one policy step (``substeps`` physics steps) towards :attr:`q_target`."""
        self._io.targets[:] = self.q_target.numpy()
        self._chunks.call("step")
        self._publish(slice(None), stepped=True)
        unstable = self._io.unstable.astype(bool)
        if unstable.any():  # MuJoCo reset those worlds itself: report them non-finite, the env resets them
            bad = torch.from_numpy(unstable)
            self._joint_q[bad, :ROOT_COORDS] = float("nan")
            self.unstable_count += int(bad.sum())

    def warm_up(self) -> None:
        """Nothing to compile ahead of a timed loop on this backend (the Newton simulator's compiles kernels)."""

    def reset_worlds(self, mask: torch.Tensor, root_pose: torch.Tensor, root_vel: torch.Tensor,
                     joint_pos: torch.Tensor, joint_vel: torch.Tensor) -> None:
        """Set the state of the worlds selected by ``mask``; the other worlds are untouched.

        Args:
            mask: (N,) bool, the worlds to reset.
            root_pose: (N, 7) root position [m] and quaternion xyzw; rows outside the mask are ignored.
            root_vel: (N, 6) root COM linear [m/s] and angular [rad/s] velocity, world frame (Newton's convention).
            joint_pos: (N, 20) joint positions, policy order (18 actuated, then the 2 fingers).
            joint_vel: (N, 20) joint velocities, policy order.
        """
        worlds = torch.nonzero(mask.cpu()).flatten().numpy()
        if worlds.size:
            pose = root_pose.detach().cpu().double().numpy()[worlds]
            vel = root_vel.detach().cpu().double().numpy()[worlds]
            quat = pose[:, 3:7][:, _WXYZ]
            quat = quat / np.maximum(np.linalg.norm(quat, axis=1, keepdims=True), 1e-12)
            rot = _quat_wxyz_to_mats(quat)
            qpos = np.repeat(self._qpos0[None], worlds.size, axis=0)
            qvel = np.zeros((worlds.size, self._raw["qvel"].shape[1]))
            qpos[:, 0:3], qpos[:, 3:7] = pose[:, 0:3], quat
            qpos[:, self._qpos_idx] = joint_pos.detach().cpu().double().numpy()[worlds]
            # MuJoCo's free joint: the body origin's linear velocity (world), the angular velocity in the body frame
            omega = vel[:, 3:6]
            com_w = np.einsum("nij,nj->ni", rot, self._trunk_ipos[worlds])
            qvel[:, 0:3] = vel[:, 0:3] - np.cross(omega, com_w)
            qvel[:, 3:6] = np.einsum("nji,nj->ni", rot, omega)
            qvel[:, self._dof_idx] = joint_vel.detach().cpu().double().numpy()[worlds]
            self._io.fingers[:] = self._finger_target.numpy()
            self._chunks.call("set_state", worlds, qpos, qvel)
            self._publish(worlds, stepped=False)
        rows = mask.cpu().view(-1, 1)
        self.torques.masked_fill_(rows, 0.0)
        self._foot_force.masked_fill_(rows.view(-1, 1, 1), 0.0)
        self._foot_sensor.masked_fill_(rows.view(-1, 1, 1), 0.0)

    # ------------------------------------------------------------------------------------------------------------
    # Randomization (between episodes; never inside the step)
    # ------------------------------------------------------------------------------------------------------------
    def set_friction(self, friction: torch.Tensor) -> None:
        """Set the friction coefficient of every robot geom, per world: ``friction`` (N,)."""
        values = friction.detach().cpu().double().numpy()
        for w, m in enumerate(self._models):
            m.geom_friction[self._robot_geoms, 0] = values[w]
        self._chunks.call("set_friction", self._robot_geoms, values)

    def set_body_randomization(self, added_base_mass: torch.Tensor, base_com_offset: torch.Tensor,
                               payload: torch.Tensor) -> None:
        """Randomize the base's mass and COM and hang a point payload at the EE, per world, as the Newton simulator
        does (:meth:`legged_manip.sim.simulator.WidowGo1Sim.set_body_randomization`).

        Args:
            added_base_mass: (N,) mass added to the arm's base link [kg].
            base_com_offset: (N, 3) shift of the arm base link's COM [m], trunk frame.
            payload: (N,) point mass at the EE frame [kg], merged into the gripper body.
        """
        add = added_base_mass.detach().cpu().double().numpy()
        off = base_com_offset.detach().cpu().double().numpy()
        pay = payload.detach().cpu().double().numpy()
        p_ab, ee = np.asarray(self.robot.arm_base_com_in_base), np.asarray(self.robot.ee_offset_in_gripper)
        base, grip = self._randomized_bodies
        n, k = self.num_envs, len(self._randomized_bodies)
        mass, ipos = np.zeros((n, k)), np.zeros((n, k, 3))
        inertia, iquat = np.zeros((n, k, 3)), np.zeros((n, k, 4))
        for w in range(n):
            if self.robot.arm_base_mass + add[w] <= 0.0:
                raise ValueError(f"added_base_mass[{w}] = {add[w]} leaves the arm base link without mass")
            bodies = [add_point_masses(
                self._mass_nominal[base], self._com_nominal[base], self._inertia_nominal[base],
                [(add[w], p_ab), (self.robot.arm_base_mass + add[w], off[w])], shift_only_second=True),
                (self._mass_nominal[grip], self._com_nominal[grip], self._inertia_nominal[grip])]
            if pay[w] > 0.0:
                bodies[1] = add_point_masses(*bodies[1], [(pay[w], ee)])
            for i, (m_i, com, tensor) in enumerate(bodies):
                principal, axes = np.linalg.eigh(tensor)
                if np.linalg.det(axes) < 0.0:
                    axes[:, 0] = -axes[:, 0]
                mujoco.mju_mat2Quat(iquat[w, i], axes.reshape(-1))
                mass[w, i], ipos[w, i], inertia[w, i] = m_i, com, principal
        for w, m in enumerate(self._models):
            m.body_mass[self._randomized_bodies], m.body_ipos[self._randomized_bodies] = mass[w], ipos[w]
            m.body_inertia[self._randomized_bodies], m.body_iquat[self._randomized_bodies] = inertia[w], iquat[w]
            self._body_com[w] = torch.as_tensor(m.body_ipos[1:])
        self._trunk_ipos = ipos[:, 0].copy()
        self._chunks.call("set_inertia", self._randomized_bodies, mass, ipos, inertia, iquat)
        self._publish(slice(None), stepped=False)

    def set_root_velocity_xy(self, vxy: torch.Tensor, mask: torch.Tensor | None = None) -> None:
        """Overwrite the horizontal root (COM) velocity [m/s] (world frame) of the worlds in ``mask`` (all by
        default)."""
        lin = self._joint_qd[:, 0:2]
        new = vxy if mask is None else torch.where(mask.unsqueeze(-1), vxy, lin)
        delta = (new - lin).double().numpy()
        worlds = np.flatnonzero(np.any(delta != 0.0, axis=1))
        if worlds.size:  # the origin's velocity moves with the COM's at a fixed rotation
            self._chunks.call("add_root_velocity", worlds, delta[worlds])
        lin.copy_(new)

    def set_finger_opening(self, opening: torch.Tensor) -> None:
        """Command the finger slide per world: ``opening`` (N,) [m] for the left finger, mirrored on the right."""
        o = opening.detach().cpu().clamp(self.robot.finger_closed, self.robot.finger_open)
        self._finger_target[:, 0] = o
        self._finger_target[:, 1] = -o
        self._io.fingers[:] = self._finger_target.numpy()

    # ------------------------------------------------------------------------------------------------------------
    # Contacts
    # ------------------------------------------------------------------------------------------------------------
    def contact_count(self) -> torch.Tensor:
        """Number of active contacts in the last step over all worlds (a 0-dim tensor)."""
        return torch.tensor(sum(self._chunks.call("contacts")))

    def bodies_touching(self, bodies_a: Sequence[int], bodies_b: Sequence[int], min_force: float = 0.0) -> torch.Tensor:
        """(N,) bool: in the last physics step, a body of ``bodies_a`` touched a body of ``bodies_b`` in that world
        with a contact force above ``min_force`` [N] (the any() of :meth:`contact_pairs`; indices in
        :attr:`body_names`)."""
        return self.contact_pairs(bodies_a, bodies_b, min_force).flatten(1).any(dim=-1)

    def contact_pairs(self, bodies_a: Sequence[int], bodies_b: Sequence[int], min_force: float = 0.0) -> torch.Tensor:
        """(N, len(bodies_a), len(bodies_b)) bool: in the last physics step, body ``bodies_a[i]`` touched body
        ``bodies_b[j]`` in that world with a contact force above ``min_force`` [N] (body indices in
        :attr:`body_names`)."""
        hits = self._chunks.call("touching_pairs", [b + 1 for b in bodies_a], [b + 1 for b in bodies_b], min_force)
        out = torch.zeros(self.num_envs, len(bodies_a), len(bodies_b), dtype=torch.bool)
        for part in hits:
            for w, i, j in part:
                out[w, i, j] = True
        return out

    def ground_touches(self, min_force: float = 1.0) -> torch.Tensor:
        """(N, B) bool: in the last physics step, body ``b`` (:attr:`body_names`) pressed a geom other than a foot
        sphere onto the ground with a contact force above ``min_force`` [N] (a calf's box, a knee, the trunk)."""
        out = torch.zeros(self.num_envs, len(self.body_names), dtype=torch.bool)
        for part in self._chunks.call("ground_touches", self._ground_geom, self._foot_geoms, min_force):
            for w, body in part:
                out[w, body - 1] = True
        return out

    @property
    def mujoco_model(self) -> mujoco.MjModel:
        """The nominal MuJoCo model of one world (before any per-world randomization)."""
        return self._nominal_model

    def close(self) -> None:
        """Stop the worker processes."""
        self._chunks.close()


def _quat_wxyz_to_mats(quats: np.ndarray) -> np.ndarray:
    """(n, 3, 3) rotation matrices of unit quaternions (n, 4) (w, x, y, z), in one batch."""
    w, x, y, z = np.moveaxis(quats, -1, 0)
    return np.stack((
        np.stack((1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)), axis=-1),
        np.stack((2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)), axis=-1),
        np.stack((2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)), axis=-1),
    ), axis=-2)


__all__ = ["MujocoWorlds", "build_world_spec"]
