"""Batched Newton simulation of a legged manipulator (a :class:`~legged_manip.robot.RobotDescription`, by default
the Go1 + WidowX 250s): N worlds on one Warp device, MuJoCo-Warp solver.

The control loop is the paper's: the task sets joint targets once per policy step (50 Hz); each of the
``substeps`` physics steps (200 Hz) recomputes an explicit PD torque from the fresh joint state,

    tau = clip(Kp * (q_target - q) - Kd * qd, -effort, effort),

and applies it as a generalized force. The fingers are not part of the policy: a stiff MuJoCo position servo holds
them at a commanded opening. Every state the task reads is a zero-copy torch view of the Warp arrays
(``wp.to_torch``), so task code runs in torch on the same device without transfers.
"""

from __future__ import annotations

import contextlib
import os
import sys
import tempfile
from collections.abc import Iterator, Sequence

import mujoco
import numpy as np
import torch
import warp as wp

wp.config.quiet = True
wp.config.log_level = wp.LOG_WARNING  # no per-module load messages
NO_CUDA_DRIVER_LINE = "Could not find or load the NVIDIA CUDA driver"


def init_warp() -> None:
    """Initialize Warp. On a machine without a CUDA driver Warp's native library prints a warning line at every
    start; that line is dropped (the device check names a missing GPU where one was asked for), any other output
    of the initialization is passed on to stderr."""
    if torch.cuda.is_available():
        wp.init()
        return
    sys.stderr.flush()
    with tempfile.TemporaryFile() as tmp:
        saved = os.dup(2)
        os.dup2(tmp.fileno(), 2)
        try:
            wp.init()
        finally:
            os.dup2(saved, 2)
            os.close(saved)
        tmp.seek(0)
        text = tmp.read().decode(errors="replace")
    sys.stderr.write("".join(line for line in text.splitlines(keepends=True) if NO_CUDA_DRIVER_LINE not in line))


init_warp()

import newton  # noqa: E402
from newton._src.solvers.mujoco.constants import SOLREF_MODE_RAW  # noqa: E402  (pinned newton; not re-exported)
from newton.sensors import SensorContact  # noqa: E402

from legged_manip.robot import RobotDescription  # noqa: E402
from legged_manip.sim.config import SimCfg  # noqa: E402
from legged_manip.sim.inertia import add_point_masses, fused_mass_properties  # noqa: E402
from legged_manip.sim.mjcf import JOINT_LIMIT_SOLIMP, JOINT_LIMIT_SOLREF  # noqa: E402
from legged_manip.sim.terrain import TerrainSampler, fractal_heights  # noqa: E402
from legged_manip.sim.views import ROOT_COORDS, ROOT_DOFS, ROOT_POS, ROOT_QUAT, BodyIndices, StateViews  # noqa: E402


@wp.kernel
def _pd_torque_kernel(
    joint_q: wp.array2d[float],
    joint_qd: wp.array2d[float],
    q_target: wp.array2d[float],
    kp: wp.array2d[float],
    kd: wp.array2d[float],
    effort: wp.array[float],
    joint_f: wp.array2d[float],
    torques: wp.array2d[float],
):
    """Explicit PD torque of the 18 actuated joints of every world, clipped to the effort limits."""
    w, j = wp.tid()
    q = joint_q[w, ROOT_COORDS + j]
    qd = joint_qd[w, ROOT_DOFS + j]
    tau = kp[w, j] * (q_target[w, j] - q) - kd[w, j] * qd
    tau = wp.clamp(tau, -effort[j], effort[j])
    joint_f[w, ROOT_DOFS + j] = tau
    torques[w, j] = tau


@wp.kernel
def _reset_kernel(
    mask: wp.array[wp.bool],
    root_pose: wp.array2d[float],
    root_vel: wp.array2d[float],
    q: wp.array2d[float],
    qd: wp.array2d[float],
    joint_q: wp.array2d[float],
    joint_qd: wp.array2d[float],
):
    """Write root pose/velocity and joint positions/velocities of the masked worlds."""
    w, k = wp.tid()
    if not mask[w]:
        return
    if k < ROOT_COORDS:
        joint_q[w, k] = root_pose[w, k]
    else:
        joint_q[w, k] = q[w, k - ROOT_COORDS]
    if k < ROOT_DOFS:
        joint_qd[w, k] = root_vel[w, k]
    elif k - ROOT_DOFS < qd.shape[1]:
        joint_qd[w, k] = qd[w, k - ROOT_DOFS]


@wp.func
def _point_velocity(body_q: wp.transform, body_qd: wp.spatial_vector, com: wp.vec3, point: wp.vec3) -> wp.vec3:
    """World velocity of the material point ``point`` (body frame) of a body whose linear twist is its COM's."""
    r = wp.quat_rotate(wp.transform_get_rotation(body_q), point - com)
    v_com = wp.vec3(body_qd[0], body_qd[1], body_qd[2])
    w = wp.vec3(body_qd[3], body_qd[4], body_qd[5])
    return v_com + wp.cross(w, r)


@wp.kernel
def _foot_velocity_kernel(
    body_q: wp.array2d[wp.transform],
    body_qd: wp.array2d[wp.spatial_vector],
    body_com: wp.array2d[wp.vec3],
    calves: wp.array[int],
    foot_offset: wp.vec3,
    foot_vel: wp.array2d[wp.vec3],
):
    """World velocity of every foot centre (a point of its calf body), per world and leg."""
    w, leg = wp.tid()
    b = calves[leg]
    foot_vel[w, leg] = _point_velocity(body_q[w, b], body_qd[w, b], body_com[w, b], foot_offset)


@wp.kernel
def _foot_sensor_kernel(
    body_q: wp.array2d[wp.transform],
    body_qd: wp.array2d[wp.spatial_vector],
    body_com: wp.array2d[wp.vec3],
    calves: wp.array[int],
    foot_offset: wp.vec3,
    foot_vel_before: wp.array2d[wp.vec3],
    foot_mass: float,
    inv_dt: float,
    sensor: wp.array2d[wp.vec3],
):
    """Net force on every foot in its calf frame: foot mass x the foot centre's acceleration over the last substep
    (Newton-Euler: contact, joint constraint and gravity together), as a force sensor with default options reads it."""
    w, leg = wp.tid()
    b = calves[leg]
    v = _point_velocity(body_q[w, b], body_qd[w, b], body_com[w, b], foot_offset)
    force_w = foot_mass * (v - foot_vel_before[w, leg]) * inv_dt
    sensor[w, leg] = wp.quat_rotate_inv(wp.transform_get_rotation(body_q[w, b]), force_w)


class WidowGo1Sim(StateViews):
    """N worlds of the Go1 + WidowX 250s on flat or rough ground, stepped at the policy rate.

    Usage: write joint targets into :attr:`q_target` (policy order, 18 joints), call :meth:`step`, read the torch
    views (:attr:`root_pos`, :attr:`joint_pos`, :attr:`foot_forces`, ...). Reset selected worlds with
    :meth:`reset_worlds`; randomize per world with :meth:`set_friction` and :meth:`set_body_randomization`.
    """

    def __init__(self, cfg: SimCfg, robot: RobotDescription | None = None) -> None:
        """Build the worlds of ``robot`` (default: the one ``cfg.robot`` names), the solver and every buffer; raises
        ValueError on an unusable device."""
        self.cfg = cfg
        self.num_envs = cfg.num_envs
        try:
            self.wp_device = wp.get_device(cfg.device)
        except Exception as err:  # Warp raises RuntimeError or ValueError depending on the string
            raise ValueError(f"sim.device: {cfg.device!r} is not available here ({err})") from err
        self.device = torch.device(str(self.wp_device) if self.wp_device.is_cuda else "cpu")
        self.robot = cfg.description if robot is None else robot
        """The robot description every world is built from."""
        self.pd = cfg.pd.resolved(self.robot)
        """The joint PD: ``cfg.pd`` with this robot's values where it leaves them ``None``."""
        self.num_actuated = self.robot.num_actuated
        self.num_joints = self.robot.num_joints

        with wp.ScopedDevice(self.wp_device):
            self._build_model()
            self._build_solver()
            self._build_buffers()
            self._graph = None
            if self.wp_device.is_cuda and cfg.use_cuda_graph:
                self._capture()

    # ------------------------------------------------------------------------------------------------------------
    # Construction
    # ------------------------------------------------------------------------------------------------------------
    def _robot_builder(self) -> newton.ModelBuilder:
        cfg, r = self.cfg, self.robot
        rb = newton.ModelBuilder()
        newton.solvers.SolverMuJoCo.register_custom_attributes(rb)
        rb.default_shape_cfg.gap = cfg.contact.gap
        rb.add_urdf(
            cfg.resolved_urdf_path,
            xform=wp.transform((0.0, 0.0, r.init_base_height), wp.quat_identity()),
            floating=True,
            collapse_fixed_joints=True,
            enable_self_collisions=True,
        )
        self._set_fused_mass_properties(rb)
        if self.newton_contacts:  # MuJoCo's own detection applies its parent filter itself
            self._filter_parent_child_contacts(rb)
        labels = [lbl.split("/")[-1] for lbl in rb.joint_label]
        # The URDF lists the non-root joints in policy order and Newton keeps the file order (depth-first), so policy
        # index i is Newton joint i.
        if tuple(labels[1:]) != r.all_joints:
            raise RuntimeError(f"URDF joint order {labels[1:]} differs from robot {r.name!r}'s {r.all_joints}")
        # Default pose, armature, and the finger servos; legs and arm are driven by explicit torques.
        default_q = (*r.default_actuated_pos, self.pd.finger_opening, -self.pd.finger_opening)
        for j, value in enumerate(default_q):
            rb.joint_q[ROOT_COORDS + j] = value
            dof = ROOT_DOFS + j
            is_finger = j >= r.num_actuated
            rb.joint_armature[dof] = 0.0 if is_finger else (
                self.pd.armature_leg if j < r.num_leg_joints else self.pd.armature_arm)
            rb.joint_target_mode[dof] = int(
                newton.JointTargetMode.POSITION if is_finger else newton.JointTargetMode.NONE)
            rb.joint_target_ke[dof] = self.pd.finger_kp if is_finger else 0.0
            rb.joint_target_kd[dof] = self.pd.finger_kd if is_finger else 0.0
            rb.joint_target_q[ROOT_COORDS + j] = value if is_finger else 0.0
        # Robot shapes win MuJoCo's contact-parameter priority over the ground: a contact takes the robot's
        # friction, so the per-world friction randomization is the effective coefficient.
        return rb

    @staticmethod
    def _filter_parent_child_contacts(rb: newton.ModelBuilder) -> None:
        """Keep the colliding shapes of every jointed parent and child body out of each other's contacts, MuJoCo's
        parent filter, for Newton's collision pipeline: Newton 1.8.0's ``collapse_fixed_joints`` loses some of the
        builder's own joint filters (the calves with their thighs, the hips with the trunk, the fingers with the
        gripper), pairs the pipeline would otherwise collide (35 N between a standing robot's gripper and each
        finger). Not for MuJoCo-Warp's detection: Newton encodes the filters into MuJoCo's ``contype`` /
        ``conaffinity`` bits, and these extra ones cost the encoding the ground's pairs."""
        colliding = int(newton.ShapeFlags.COLLIDE_SHAPES)
        for parent, child in zip(rb.joint_parent, rb.joint_child, strict=True):
            if parent < 0:
                continue
            for a in rb.body_shapes.get(parent, ()):
                for b in rb.body_shapes.get(child, ()):
                    if rb.shape_flags[a] & colliding and rb.shape_flags[b] & colliding:
                        rb.add_shape_collision_filter_pair(a, b)

    def _set_fused_mass_properties(self, rb: newton.ModelBuilder) -> None:
        """Give every body the mass properties of its fused links (:func:`fused_mass_properties`): Newton 1.8.0's
        ``collapse_fixed_joints`` adds a fused child's inertia about the joint origin and never moves the sum to the
        merged COM (a calf's Ixx +72 % with its foot, ``gripper_link`` +83 %)."""
        props = fused_mass_properties(self.cfg.resolved_urdf_path)
        for i, label in enumerate(rb.body_label):
            name = label.split("/")[-1]
            if name not in props:
                raise RuntimeError(f"Newton body {name!r} is no fused body of {self.cfg.resolved_urdf_path}")
            p = props[name]
            rb.body_mass[i] = p.mass
            rb.body_inv_mass[i] = 1.0 / p.mass if p.mass > 0.0 else 0.0
            rb.body_com[i] = wp.vec3(*p.com)
            rb.body_inertia[i] = wp.mat33(*p.inertia.ravel())
            rb.body_inv_inertia[i] = wp.mat33(*(np.linalg.inv(p.inertia) if p.mass > 0.0 else p.inertia).ravel())

    def _build_model(self) -> None:
        cfg, r = self.cfg, self.robot
        rb = self._robot_builder()
        self._bodies_per_world = rb.body_count
        self._shapes_per_world = rb.shape_count
        self._coords_per_world = rb.joint_coord_count
        self._dofs_per_world = rb.joint_dof_count
        body_names = [lbl.split("/")[-1] for lbl in rb.body_label]
        self.body_names = tuple(body_names)
        self.body_idx = BodyIndices(
            base=body_names.index(r.base_body),
            calves=tuple(body_names.index(n) for n in r.calf_bodies),
            gripper=body_names.index(r.gripper_body),
        )
        # Foot collision spheres: the sphere shapes on the calves that collide.
        sphere = int(newton.GeoType.SPHERE)
        self._foot_shapes = []
        for calf in self.body_idx.calves:
            cands = [s for s in range(rb.shape_count)
                     if rb.shape_body[s] == calf and rb.shape_type[s] == sphere
                     and rb.shape_flags[s] & int(newton.ShapeFlags.COLLIDE_SHAPES)]
            if len(cands) != 1:
                raise RuntimeError(f"expected one foot collision sphere on body {body_names[calf]}, got {cands}")
            self._foot_shapes.append(cands[0])
        self._robot_collision_shapes = [
            s for s in range(rb.shape_count) if rb.shape_flags[s] & int(newton.ShapeFlags.COLLIDE_SHAPES)]
        self._base_mass_nominal = float(rb.body_mass[self.body_idx.base])
        self._gripper_mass_nominal = float(rb.body_mass[self.body_idx.gripper])
        self.total_mass = float(sum(rb.body_mass))

        builder = newton.ModelBuilder()
        newton.solvers.SolverMuJoCo.register_custom_attributes(builder)
        spacing = (cfg.env_spacing, cfg.env_spacing, 0.0)
        builder.replicate(rb, cfg.num_envs, spacing=spacing)
        ground_cfg = newton.ModelBuilder.ShapeConfig(mu=cfg.terrain.friction, gap=cfg.contact.gap)
        if cfg.terrain.kind == "flat":
            builder.add_ground_plane(cfg=ground_cfg)
            self.terrain = TerrainSampler.flat(self.device)
        else:
            heights = fractal_heights(cfg.terrain)
            nrow, ncol = heights.shape
            hx, hy = cfg.terrain.size[0] / 2.0, cfg.terrain.size[1] / 2.0
            hfield = newton.Heightfield(data=heights, nrow=nrow, ncol=ncol, hx=hx, hy=hy,
                                        min_z=float(heights.min()), max_z=float(heights.max()))
            builder.add_shape_heightfield(heightfield=hfield, cfg=ground_cfg)
            self.terrain = TerrainSampler(torch.as_tensor(heights, device=self.device), (hx, hy))
        self.model = builder.finalize(device=self.wp_device)
        # One joint-limit model for both backends: MuJoCo's raw solref / solimp of the MuJoCo C model on every joint,
        # instead of the per-joint soft limits Newton derives from its joint_limit_ke / kd.
        limit_mode = self.model.mujoco.solreflimit_mode.numpy()
        limit_mode[:] = SOLREF_MODE_RAW
        self.model.mujoco.solreflimit_mode.assign(limit_mode)
        self.model.mujoco.solreflimit.assign(np.tile(np.float32(JOINT_LIMIT_SOLREF), (len(limit_mode), 1)))
        self.model.mujoco.solimplimit.assign(np.tile(np.float32(JOINT_LIMIT_SOLIMP), (len(limit_mode), 1)))
        # Give every robot shape priority 1 over the ground (priority 0).
        priority = self.model.mujoco.geom_priority.numpy()
        n_robot_shapes = self._shapes_per_world * cfg.num_envs
        priority[:n_robot_shapes] = 1
        self.model.mujoco.geom_priority.assign(priority)
        if self.model.body_count != self._bodies_per_world * cfg.num_envs:
            raise RuntimeError("unexpected body layout after replication")

    @property
    def newton_contacts(self) -> bool:
        """Whether Newton's collision pipeline finds the contacts (``contact.pipeline == "newton"``) rather than
        MuJoCo-Warp's own detection inside the solver step."""
        return self.cfg.contact.pipeline == "newton"

    def _build_solver(self) -> None:
        cfg = self.cfg
        self.solver = newton.solvers.SolverMuJoCo(
            self.model,
            nconmax=cfg.contact.nconmax_per_world,
            njmax=cfg.contact.njmax_per_world,
            cone="pyramidal",
            integrator="implicitfast",
            use_mujoco_contacts=not self.newton_contacts,
        )
        n, per_world = cfg.num_envs, self._shapes_per_world
        foot_shapes = [w * per_world + s for w in range(n) for s in self._foot_shapes]
        self.contact_sensor = SensorContact(self.model, sensing_shapes=foot_shapes, request_contact_attributes=False)
        self.collision_pipeline = newton.CollisionPipeline(
            self.model, rigid_contact_max=self.solver.get_max_contact_count(), soft_contact_max=0)
        self.contacts = self.collision_pipeline.contacts()
        kinds = set(self.contact_sensor.solver_observable_kinds)
        if not self.wp_device.is_cpu:
            kinds.add(self.solver.ObservableKind.OVERFLOW)
        self.observables = self.solver.observables(kinds=kinds, contacts=self.contacts)

    def _build_buffers(self) -> None:
        n = self.num_envs
        self.state_0 = self.model.state()
        self.state_1 = self.model.state()
        self.control = self.model.control()
        newton.eval_fk(self.model, self.state_0.joint_q, self.state_0.joint_qd, self.state_0)

        # Zero-copy torch views of the state (stable: the substep loop always ends on state_0's buffers).
        self._joint_q = wp.to_torch(self.state_0.joint_q).view(n, self._coords_per_world)
        self._joint_qd = wp.to_torch(self.state_0.joint_qd).view(n, self._dofs_per_world)
        self._body_q = wp.to_torch(self.state_0.body_q).view(n, self._bodies_per_world, 7)
        self._body_qd = wp.to_torch(self.state_0.body_qd).view(n, self._bodies_per_world, 6)
        self._body_com = wp.to_torch(self.model.body_com).view(n, self._bodies_per_world, 3)
        self._foot_force = wp.to_torch(self.contact_sensor.total_force).view(n, self.robot.num_legs, 3)
        # (state, joint_q as (N, coords), joint_qd as (N, dofs)) of both state buffers, built once; a step starts and
        # ends on the first slot, whose arrays back every torch view above.
        self._slots = tuple(
            (st, st.joint_q.reshape((n, self._coords_per_world)), st.joint_qd.reshape((n, self._dofs_per_world)))
            for st in (self.state_0, self.state_1)
        )
        # (body_q, body_qd) of both slots as (N, bodies) arrays, for the foot-sensor kernels.
        nb = self._bodies_per_world
        self._slot_bodies = tuple((st.body_q.reshape((n, nb)), st.body_qd.reshape((n, nb)))
                                  for st in (self.state_0, self.state_1))
        self._wp_body_com = self.model.body_com.reshape((n, nb))
        self._wp_calves = wp.array(self.body_idx.calves, dtype=int)
        self._wp_foot_vel = wp.zeros((n, self.robot.num_legs), dtype=wp.vec3)
        self._wp_foot_sensor = wp.zeros((n, self.robot.num_legs), dtype=wp.vec3)
        self._foot_sensor = wp.to_torch(self._wp_foot_sensor)  # (N, 4, 3)
        self._wp_joint_f2 = self.control.joint_f.reshape((n, self._dofs_per_world))

        # Control inputs: joint targets (policy order), per-world gains, effort limits, finger targets.
        na = self.num_actuated
        r = self.robot
        kp = [self.pd.leg_kp] * r.num_leg_joints + [self.pd.arm_kp] * r.num_arm_joints
        kd = [self.pd.leg_kd] * r.num_leg_joints + [self.pd.arm_kd] * r.num_arm_joints
        self.nominal_kp = torch.tensor(kp, device=self.device)
        self.nominal_kd = torch.tensor(kd, device=self.device)
        self.effort_limit = torch.tensor([r.effort_limits[j] for j in r.actuated_joints], device=self.device)
        self.default_q = torch.tensor(r.default_actuated_pos, device=self.device)
        self.q_target = self.default_q.repeat(n, 1).contiguous()
        """(N, 18) joint position targets [rad], policy order. Written by the task each policy step."""
        self._kp = self.nominal_kp.repeat(n, 1).contiguous()  # (N, 18): the PD kernel reads gains per world
        self._kd = self.nominal_kd.repeat(n, 1).contiguous()
        self.torques = torch.zeros(n, na, device=self.device)
        """(N, 18) PD torques of the last physics substep [N·m], policy order."""
        self._wp_q_target = wp.from_torch(self.q_target)
        self._wp_kp = wp.from_torch(self._kp)
        self._wp_kd = wp.from_torch(self._kd)
        self._wp_effort = wp.from_torch(self.effort_limit)
        self._wp_torques = wp.from_torch(self.torques)
        self._finger_target = wp.to_torch(self.control.joint_target_q).view(n, self._coords_per_world)[
            :, ROOT_COORDS + r.num_actuated:]
        self._finger_target[:, 0] = self.pd.finger_opening
        self._finger_target[:, 1] = -self.pd.finger_opening

        # Constant offsets and indices, kept on the device (no host-to-device copies per step).
        self._ee_offset = torch.tensor(r.ee_offset_in_gripper, device=self.device)
        self._foot_offset = torch.tensor(r.foot_offset_in_calf, device=self.device)
        self._calf_idx = torch.tensor(self.body_idx.calves, device=self.device)

        # Reset staging buffers.
        self._reset_mask = torch.zeros(n, dtype=torch.bool, device=self.device)
        self._reset_root_pose = torch.zeros(n, ROOT_COORDS, device=self.device)
        self._reset_root_vel = torch.zeros(n, ROOT_DOFS, device=self.device)
        self._reset_q = torch.zeros(n, self.num_joints, device=self.device)
        self._reset_qd = torch.zeros(n, self.num_joints, device=self.device)
        self._wp_fk_mask = wp.from_torch(self._reset_mask, dtype=wp.bool)

        # Randomizable body properties (host copies of the nominal values).
        self._mass_nominal = self.model.body_mass.numpy().copy()
        self._com_nominal = self.model.body_com.numpy().copy()
        self._inertia_nominal = self.model.body_inertia.numpy().copy()
        self.overflow_count = torch.zeros((), dtype=torch.long, device=self.device)
        """Steps in which some world overflowed a MuJoCo-Warp buffer (contacts, constraints); CUDA only."""

    def _substeps(self) -> None:
        n, dt = self.num_envs, self.cfg.physics_dt
        cur, nxt = self._slots
        bodies, next_bodies = self._slot_bodies
        legs = (n, self.robot.num_legs)
        foot = wp.vec3(*self.robot.foot_offset_in_calf)
        for i in range(self.cfg.substeps):
            wp.launch(
                _pd_torque_kernel, dim=(n, self.num_actuated),
                inputs=[cur[1], cur[2], self._wp_q_target, self._wp_kp, self._wp_kd, self._wp_effort],
                outputs=[self._wp_joint_f2, self._wp_torques],
            )
            last = i == self.cfg.substeps - 1
            if last:  # the foot velocities before the last substep, for the emulated force sensor
                wp.launch(_foot_velocity_kernel, dim=legs,
                          inputs=[bodies[0], bodies[1], self._wp_body_com, self._wp_calves, foot],
                          outputs=[self._wp_foot_vel])
            if self.newton_contacts:  # Newton finds the contacts of this substep's start state
                self.collision_pipeline.collide(cur[0], self.contacts)
            self.solver.step(cur[0], nxt[0], self.control, self.contacts, dt,
                             observables=self.observables if last else None)
            cur, nxt = nxt, cur
            bodies, next_bodies = next_bodies, bodies
        if cur is not self._slots[0]:  # an odd number of substeps: copy the result back into the first slot
            self._slots[0][0].assign(cur[0])
        first = self._slot_bodies[0]
        wp.launch(_foot_sensor_kernel, dim=legs,
                  inputs=[first[0], first[1], self._wp_body_com, self._wp_calves, foot, self._wp_foot_vel,
                          self.robot.foot_mass, 1.0 / dt],
                  outputs=[self._wp_foot_sensor])
        self.contact_sensor.update(self.state_0, self.contacts, observables=self.observables)

    def _capture(self, record: bool = True) -> None:
        """Warm up (one real policy step: compiles kernels, allocates solver scratch), record one policy step into a
        CUDA graph (``record``; a capture only records), and put the state back as built, so that the graph's first
        replay starts where an eager sim's first step does. ``record=False`` runs the same warm-up alone (the CPU's
        check of this path)."""
        with self._state_kept():
            self._substeps()
            if record:
                with wp.ScopedCapture(device=self.wp_device) as capture:
                    self._substeps()
                self._graph = capture.graph

    @contextlib.contextmanager
    def _state_kept(self) -> Iterator[None]:
        """Run the body, then put every world's joint state back as it was before, clear the solver's warm start as
        after construction, and zero the torques and foot readings (they read zero until the next step)."""
        n = self.num_envs
        joint_q, joint_qd = self._joint_q.clone(), self._joint_qd.clone()
        yield
        self.reset_worlds(torch.ones(n, dtype=torch.bool, device=self.device), joint_q[:, :ROOT_COORDS],
                          joint_qd[:, :ROOT_DOFS], joint_q[:, ROOT_COORDS:], joint_qd[:, ROOT_DOFS:])
        data = getattr(self.solver, "mjw_data", None)
        for name in ("qacc_warmstart", "cqacc_warmstart"):
            buffer = getattr(data, name, None)
            if buffer is not None:
                buffer.zero_()

    # ------------------------------------------------------------------------------------------------------------
    # Stepping and reset
    # ------------------------------------------------------------------------------------------------------------
    def step(self) -> None:
        """Advance every world by one policy step (``substeps`` physics steps) towards :attr:`q_target`."""
        with wp.ScopedDevice(self.wp_device):
            if self._graph is not None:
                wp.capture_launch(self._graph)
            else:
                self._substeps()
        if self.observables.overflow is not None:
            overflow = wp.to_torch(self.observables.overflow)
            self.overflow_count += (overflow != 0).any().long()

    def warm_up(self) -> None:
        """Step every world once and put the state back as it was: compiles the step's kernels ahead of a timed loop
        (minutes on a cold kernel cache) without changing what follows. The solver's warm start is cleared as after
        construction; torques and foot readings read zero until the next step."""
        with self._state_kept():
            self.step()

    def reset_worlds(self, mask: torch.Tensor, root_pose: torch.Tensor, root_vel: torch.Tensor,
                     joint_pos: torch.Tensor, joint_vel: torch.Tensor) -> None:
        """Set the state of the worlds selected by ``mask``; the other worlds are untouched.

        Args:
            mask: (N,) bool, the worlds to reset.
            root_pose: (N, 7) root position [m] and quaternion xyzw; rows outside the mask are ignored.
            root_vel: (N, 6) root linear [m/s] and angular [rad/s] velocity, world frame.
            joint_pos: (N, 20) joint positions, policy order (18 actuated, then the 2 fingers).
            joint_vel: (N, 20) joint velocities, policy order.
        """
        self._reset_mask.copy_(mask)
        self._reset_root_pose.copy_(root_pose)
        self._reset_root_vel.copy_(root_vel)
        self._reset_q.copy_(joint_pos)
        self._reset_qd.copy_(joint_vel)
        with wp.ScopedDevice(self.wp_device):
            wp.launch(
                _reset_kernel, dim=(self.num_envs, self._coords_per_world),
                inputs=[self._wp_fk_mask, wp.from_torch(self._reset_root_pose), wp.from_torch(self._reset_root_vel),
                        wp.from_torch(self._reset_q), wp.from_torch(self._reset_qd)],
                outputs=[self._slots[0][1], self._slots[0][2]],
            )
            # eval_fk's mask selects articulations; there is one articulation per world.
            newton.eval_fk(self.model, self.state_0.joint_q, self.state_0.joint_qd, self.state_0,
                           mask=self._wp_fk_mask)
        # masked_fill_, not boolean indexing: indexing by a mask syncs with the host on CUDA
        rows = mask.view(-1, 1)
        self.torques.masked_fill_(rows, 0.0)
        self._foot_force.masked_fill_(rows.view(-1, 1, 1), 0.0)
        self._foot_sensor.masked_fill_(rows.view(-1, 1, 1), 0.0)

    # ------------------------------------------------------------------------------------------------------------
    # Randomization (host side, at construction or between episodes; never inside the step)
    # ------------------------------------------------------------------------------------------------------------
    def set_friction(self, friction: torch.Tensor) -> None:
        """Set the friction coefficient of every robot shape, per world: ``friction`` (N,)."""
        mu = self.model.shape_material_mu.numpy()
        values = friction.detach().cpu().numpy()
        for w in range(self.num_envs):
            base = w * self._shapes_per_world
            mu[[base + s for s in self._robot_collision_shapes]] = values[w]
        self.model.shape_material_mu.assign(mu)
        self.solver.notify_model_changed(newton.ModelFlags.SHAPE_PROPERTIES)

    def set_body_randomization(self, added_base_mass: torch.Tensor, base_com_offset: torch.Tensor,
                               payload: torch.Tensor) -> None:
        """Randomize the base's mass and COM and hang a point payload at the EE, per world.

        The reference applies the added mass and COM shift to its body 0, the arm's base link (0.539 kg), which is
        welded to the trunk. Here that link is merged into the trunk body, so the same change is applied to the
        merged body: the arm base's share (m_ab + dm) moves by the offset and dm sits at the arm base's COM.

        Args:
            added_base_mass: (N,) mass added to the arm's base link [kg] (>= -0.5 kg in the reference range).
            base_com_offset: (N, 3) shift of the arm base link's COM [m], trunk frame.
            payload: (N,) point mass at the EE frame [kg], merged into the gripper body (parallel-axis rule).
        """
        nb, bi = self._bodies_per_world, self.body_idx
        add = added_base_mass.detach().cpu().numpy().astype(np.float64)
        off = base_com_offset.detach().cpu().numpy().astype(np.float64)
        pay = payload.detach().cpu().numpy().astype(np.float64)
        mass, com_arr = self._mass_nominal.astype(np.float64), self._com_nominal.astype(np.float64)
        inertia = self._inertia_nominal.astype(np.float64)
        p_ab = np.asarray(self.robot.arm_base_com_in_base)
        ee = np.asarray(self.robot.ee_offset_in_gripper)
        for w in range(self.num_envs):
            if self.robot.arm_base_mass + add[w] <= 0.0:
                raise ValueError(f"added_base_mass[{w}] = {add[w]} leaves the arm base link without mass")
            b = w * nb + bi.base
            mass[b], com_arr[b], inertia[b] = add_point_masses(
                mass[b], com_arr[b], inertia[b],
                [(add[w], p_ab), (self.robot.arm_base_mass + add[w], off[w])], shift_only_second=True)
            if pay[w] > 0.0:
                g = w * nb + bi.gripper
                mass[g], com_arr[g], inertia[g] = add_point_masses(mass[g], com_arr[g], inertia[g], [(pay[w], ee)])
        self.model.body_mass.assign(mass.astype(np.float32))
        self.model.body_com.assign(com_arr.astype(np.float32))
        self.model.body_inertia.assign(inertia.astype(np.float32))
        inv_mass = np.where(mass > 0, 1.0 / np.maximum(mass, 1e-12), 0.0).astype(np.float32)
        self.model.body_inv_mass.assign(inv_mass)
        self.model.body_inv_inertia.assign(np.linalg.inv(inertia).astype(np.float32))
        self.solver.notify_model_changed(newton.ModelFlags.BODY_INERTIAL_PROPERTIES)

    def set_root_velocity_xy(self, vxy: torch.Tensor, mask: torch.Tensor | None = None) -> None:
        """Overwrite the horizontal root velocity [m/s] (world frame) of the worlds in ``mask`` (all by default)."""
        lin = self._joint_qd[:, 0:2]
        lin.copy_(vxy if mask is None else torch.where(mask.unsqueeze(-1), vxy, lin))

    def set_finger_opening(self, opening: torch.Tensor) -> None:
        """Command the finger slide per world: ``opening`` (N,) [m] for the left finger, mirrored on the right."""
        o = opening.clamp(self.robot.finger_closed, self.robot.finger_open)
        self._finger_target[:, 0] = o
        self._finger_target[:, 1] = -o

    def ground_touches(self, min_force: float = 1.0) -> torch.Tensor:
        """(N, B) bool: in the last substep, body ``b`` (:attr:`body_names`) pressed a shape other than a foot sphere
        onto the ground with a contact force above ``min_force`` [N] (a calf's box, a knee, the trunk). Reads the
        solver's contacts, as :meth:`bodies_touching`."""
        nb, per_world = self._bodies_per_world, self._shapes_per_world
        shape0, shape1, count, force, shape_body = self._contacts_of_last_substep()
        robot_shapes = per_world * self.num_envs  # the robots' shapes come first, the ground after them
        foot = torch.zeros(per_world, dtype=torch.bool, device=self.device)
        foot[list(self._foot_shapes)] = True
        active = (torch.arange(shape0.shape[0], device=self.device) < count) & (force > min_force)
        out = torch.zeros(self.num_envs * nb, device=self.device)
        for mine, theirs in ((shape0, shape1), (shape1, shape0)):
            robot = (mine >= 0) & (mine < robot_shapes)
            ground = (theirs >= robot_shapes) | ((theirs >= 0) & (shape_body[theirs.clamp(min=0)] < 0))
            hit = active & robot & ground & ~foot[mine.clamp(min=0) % per_world]
            body = shape_body[mine.clamp(min=0)].clamp(min=0)
            out.index_put_((body,), hit.float(), accumulate=True)
        return out.view(self.num_envs, nb) > 0

    def _contacts_of_last_substep(self) -> tuple[torch.Tensor, ...]:
        """The solver's contacts of the last substep, as torch views: ``shape0``, ``shape1`` (C,) global shape ids
        (-1: unused slot), ``count`` (1,) of the slots in use, ``force`` (C,) the norm of the linear contact force
        [N], and ``shape_body``, the global body id of every shape (-1: the ground)."""
        if self.observables.contact_f is None:
            raise RuntimeError("the solver observables hold no contact forces (CONTACT_F was not requested)")
        return (wp.to_torch(self.contacts.rigid_contact_shape0).long(),
                wp.to_torch(self.contacts.rigid_contact_shape1).long(),
                wp.to_torch(self.contacts.rigid_contact_count),
                wp.to_torch(self.observables.contact_f)[:, 0:3].norm(dim=-1),
                wp.to_torch(self.model.shape_body).long())

    @property
    def mujoco_model(self) -> mujoco.MjModel:
        """The MuJoCo model (one world) that MuJoCo-Warp steps: Newton's conversion of :attr:`model`, what the
        parity command compares with the MuJoCo C backend's."""
        return self.solver.mj_model

    def collision_body_pairs(self) -> set[tuple[str, str]]:
        """The body pairs (sorted names, the ground as ``"world"``) whose shapes Newton's collision pipeline tests in
        the first world: :func:`legged_manip.sim.mj_params.collision_pairs` of MuJoCo C's model is the same set."""
        shape_body = self.model.shape_body.numpy()
        nb = self._bodies_per_world
        pairs = set()
        for a, b in self.model.shape_contact_pairs.numpy():
            bodies = (int(shape_body[a]), int(shape_body[b]))
            if max(bodies) >= nb or max(bodies) < 0:  # another world's pair
                continue
            pairs.add(tuple(sorted("world" if body < 0 else self.body_names[body] for body in bodies)))
        return pairs

    def contact_count(self) -> torch.Tensor:
        """Number of active contacts in the last step over all worlds (a 0-dim tensor)."""
        return wp.to_torch(self.solver.mjw_data.nacon)[0].clone()

    def bodies_touching(self, bodies_a: Sequence[int], bodies_b: Sequence[int], min_force: float = 0.0) -> torch.Tensor:
        """(N,) bool: in the last substep, a body of ``bodies_a`` touched a body of ``bodies_b`` in that world (the
        any() of :meth:`contact_pairs` over the pairs). Body indices are per world (positions in :attr:`body_names`).
        """
        return self.contact_pairs(bodies_a, bodies_b, min_force).flatten(1).any(dim=-1)

    def contact_pairs(self, bodies_a: Sequence[int], bodies_b: Sequence[int], min_force: float = 0.0) -> torch.Tensor:
        """(N, len(bodies_a), len(bodies_b)) bool: in the last substep, body ``bodies_a[i]`` touched body
        ``bodies_b[j]`` in that world. Body indices are per world.

        Reads the contacts of the last substep (:attr:`contacts`: MuJoCo-Warp's, exported there, or Newton's) and
        counts a pair when the norm of its contact force exceeds ``min_force`` [N]; pairs merely within the detection
        gap carry no force and do not count. No host sync: the contacts that match no pair go to a spare slot.
        """
        nb, na, nbb = self._bodies_per_world, len(bodies_a), len(bodies_b)
        shape0, shape1, count, force, shape_body = self._contacts_of_last_substep()
        body0 = shape_body[shape0.clamp(min=0)]
        body1 = shape_body[shape1.clamp(min=0)]
        pos_a = torch.full((nb,), -1, dtype=torch.long, device=self.device)
        pos_b = torch.full((nb,), -1, dtype=torch.long, device=self.device)
        pos_a[list(bodies_a)] = torch.arange(na, device=self.device)
        pos_b[list(bodies_b)] = torch.arange(nbb, device=self.device)
        local0, local1 = body0.remainder(nb), body1.remainder(nb)
        active = torch.arange(shape0.shape[0], device=self.device) < count
        valid = active & (shape0 >= 0) & (shape1 >= 0) & (body0 >= 0) & (body1 >= 0) & (force > min_force)
        world = body0.clamp(min=0) // nb
        spare = self.num_envs * na * nbb
        out = torch.zeros(spare + 1, dtype=torch.bool, device=self.device)
        for ia, ib in ((pos_a[local0], pos_b[local1]), (pos_a[local1], pos_b[local0])):
            hit = valid & (ia >= 0) & (ib >= 0)
            out.scatter_(0, torch.where(hit, (world * na + ia.clamp(min=0)) * nbb + ib.clamp(min=0), spare), True)
        return out[:spare].view(self.num_envs, na, nbb)


__all__ = ["ROOT_COORDS", "ROOT_DOFS", "ROOT_POS", "ROOT_QUAT", "WidowGo1Sim"]
