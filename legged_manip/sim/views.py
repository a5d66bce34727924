"""The state views both simulation backends give the task (torch tensors of one layout, on the sim device).

A backend (:class:`~legged_manip.sim.simulator.WidowGo1Sim` on Newton, :class:`~legged_manip.sim.mujoco_backend.
MujocoWorlds` on MuJoCo C) fills these buffers, per world ``N`` and body ``B`` of :attr:`body_names`:

- ``_joint_q`` (N, 7 + J): root position, root quaternion xyzw, joint positions (policy order);
- ``_joint_qd`` (N, 6 + J): root COM linear velocity and angular velocity (world frame), joint velocities;
- ``_body_q`` (N, B, 7): body origin and quaternion xyzw; ``_body_qd`` (N, B, 6): COM linear and angular velocity
  (world frame); ``_body_com`` (N, B, 3): COM in the body frame;
- ``_foot_force`` (N, L, 3) contact force on each foot (world frame); ``_foot_sensor`` (N, L, 3) the emulated foot
  force sensor (calf frame);
- ``_ee_offset`` (3,), ``_foot_offset`` (3,), ``_calf_idx`` (L,): constants of the robot description;

and sets ``cfg`` (:class:`~legged_manip.sim.config.SimCfg`), ``robot``, ``body_idx``, ``num_envs`` and ``terrain``
(a :class:`~legged_manip.sim.terrain.TerrainSampler`). :class:`StateViews` reads them; the task never learns which
backend runs.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch

from legged_manip.math_utils import quat_rotate

ROOT_POS = slice(0, 3)
"""Root position in ``joint_q``."""
ROOT_QUAT = slice(3, 7)
"""Root quaternion (xyzw) in ``joint_q``."""
ROOT_COORDS = 7
"""Coordinates of the free root joint in ``joint_q``: position xyz, then quaternion xyzw."""
ROOT_DOFS = 6
"""Degrees of freedom of the free root joint in ``joint_qd``: linear xyz, then angular xyz (world frame)."""


@dataclass
class BodyIndices:
    """Indices (within one world, in the backend's ``body_names``) of the bodies the task reads."""

    base: int
    calves: tuple[int, ...]
    gripper: int


class StateViews:
    """Read-only views of a backend's state buffers (see the module docstring for what a backend provides)."""

    @property
    def root_pos(self) -> torch.Tensor:
        """(N, 3) trunk origin position [m], world frame."""
        return self._joint_q[:, ROOT_POS]

    @property
    def root_quat(self) -> torch.Tensor:
        """(N, 4) trunk orientation, quaternion xyzw."""
        return self._joint_q[:, ROOT_QUAT]

    @property
    def root_ang_vel_w(self) -> torch.Tensor:
        """(N, 3) trunk angular velocity [rad/s], world frame."""
        return self._body_qd[:, self.body_idx.base, 3:6]

    @property
    def root_lin_vel_w(self) -> torch.Tensor:
        """(N, 3) velocity of the trunk origin [m/s], world frame (from the COM velocity: v_o = v_c + w x (o - c))."""
        b = self.body_idx.base
        v_com = self._body_qd[:, b, 0:3]
        w = self._body_qd[:, b, 3:6]
        q = self._body_q[:, b, 3:7]
        com_w = quat_rotate(q, self._body_com[:, b])
        return v_com - torch.cross(w, com_w, dim=-1)

    @property
    def joint_pos(self) -> torch.Tensor:
        """(N, 20) joint positions, policy order (18 actuated [rad], then the 2 finger slides [m])."""
        return self._joint_q[:, ROOT_COORDS:]

    @property
    def joint_vel(self) -> torch.Tensor:
        """(N, 20) joint velocities, policy order."""
        return self._joint_qd[:, ROOT_DOFS:]

    @property
    def body_pos(self) -> torch.Tensor:
        """(N, B, 3) positions of every body's origin [m], world frame; names in :attr:`body_names`."""
        return self._body_q[..., 0:3]

    @property
    def body_quat(self) -> torch.Tensor:
        """(N, B, 4) orientations of every body, quaternion xyzw."""
        return self._body_q[..., 3:7]

    def ee_pos(self) -> torch.Tensor:
        """(N, 3) position of ``ee_gripper_link`` [m], world frame."""
        g = self.body_idx.gripper
        offset = self._ee_offset.expand(self.num_envs, 3)
        return self._body_q[:, g, 0:3] + quat_rotate(self._body_q[:, g, 3:7], offset)

    def ee_quat(self) -> torch.Tensor:
        """(N, 4) orientation of ``ee_gripper_link`` (that of the gripper body), quaternion xyzw."""
        return self._body_q[:, self.body_idx.gripper, 3:7]

    def foot_pos(self) -> torch.Tensor:
        """(N, 4, 3) foot centres [m], world frame, legs FR, FL, RR, RL."""
        calves = self._body_q[:, self._calf_idx]  # (N, 4, 7)
        offset = self._foot_offset.expand(self.num_envs, self.robot.num_legs, 3)
        return calves[..., 0:3] + quat_rotate(calves[..., 3:7], offset)

    def foot_quat(self) -> torch.Tensor:
        """(N, 4, 4) foot orientations (those of the calves), quaternion xyzw, legs FR, FL, RR, RL."""
        return self._body_q[:, self._calf_idx, 3:7]

    @property
    def foot_forces(self) -> torch.Tensor:
        """(N, 4, 3) total contact force on each foot sphere [N], world frame, after the last substep."""
        return self._foot_force

    @property
    def foot_sensor_forces(self) -> torch.Tensor:
        """(N, 4, 3) emulated foot force sensor [N], each foot's calf frame, legs FR, FL, RR, RL.

        The net force on the foot link, as the reference's simulator reports it with default sensor options: the foot
        mass (``robot.foot_mass``) times the foot centre's acceleration over the last physics substep, i.e. contact,
        joint-constraint and gravity forces together. A resting foot reads about zero whatever it carries; impacts
        and swing accelerations read large. (The foot's rotational inertia, ~1e-5 kg m^2, and its torque are left
        out.) The support force is :attr:`foot_forces`.
        """
        return self._foot_sensor

    def foot_contact(self) -> torch.Tensor:
        """(N, 4) bool: the norm of the foot's contact force exceeds ``contact.foot_contact_threshold``."""
        return self._foot_force.norm(dim=-1) > self.cfg.contact.foot_contact_threshold
    def terrain_height(self, xy: torch.Tensor) -> torch.Tensor:
        """Ground height [m] under world positions ``xy`` (..., 2)."""
        return self.terrain.height_at(xy)

    @property
    def policy_dt(self) -> float:
        """Duration of one :meth:`step` [s]."""
        return self.cfg.policy_dt


__all__ = ["ROOT_COORDS", "ROOT_DOFS", "ROOT_POS", "ROOT_QUAT", "BodyIndices", "StateViews"]
