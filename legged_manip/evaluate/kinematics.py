"""Forward kinematics, Jacobian and damped-least-squares IK of a robot's arm chain, in torch.

The chain is read from the URDF of a :class:`~legged_manip.robot.RobotDescription` (``robot.urdf_path``): every
joint from the base body (``robot.base_body``, the trunk of the Go1) to the EE frame (``robot.ee_body``), fixed ones
folded into their neighbours' origins. Positions are in the base frame, batched over any number of configurations
(N, A) in policy order (``robot.arm_joints``, A of them: 6 on the WidowX 250s).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated

import torch

from confcheck import Range
from legged_manip.evaluate.checks import check_config
from legged_manip.robot import RobotDescription


@dataclass(frozen=True)
class ChainJoint:
    """One joint of the chain as the URDF gives it."""

    name: str
    kind: str
    """``revolute`` or ``fixed`` (the only kinds on the arm)."""
    xyz: tuple[float, float, float]
    """Origin of the child frame in the parent frame [m]."""
    rpy: tuple[float, float, float]
    """Fixed-axis roll, pitch, yaw of the child frame in the parent frame [rad]."""
    axis: tuple[float, float, float]
    """Rotation axis in the child frame (unit; zeros for fixed joints)."""
    lower: float
    """Lower limit [rad] (0 for fixed joints)."""
    upper: float
    """Upper limit [rad] (0 for fixed joints)."""


def _floats(text: str | None, default: str) -> tuple[float, float, float]:
    values = tuple(float(v) for v in (text or default).split())
    if len(values) != 3:
        raise ValueError(f"expected 3 numbers, got {text!r}")
    return values  # type: ignore[return-value]


def read_chain(urdf_path: Path | str, root: str, tip: str) -> list[ChainJoint]:
    """The joints from ``root`` to ``tip`` in order, parsed from the URDF (for a robot:
    ``read_chain(robot.urdf_path, robot.base_body, robot.ee_body)``).

    Raises:
        ValueError: when ``tip`` is not below ``root`` or a joint on the way is neither revolute nor fixed.
    """
    tree = ET.parse(urdf_path).getroot()
    by_child = {j.find("child").attrib["link"]: j for j in tree.iter("joint")}  # type: ignore[union-attr]
    chain: list[ChainJoint] = []
    link = tip
    while link != root:
        if link not in by_child:
            raise ValueError(f"{tip} is not below {root} in {urdf_path}")
        j = by_child[link]
        kind = j.attrib["type"]
        if kind not in ("revolute", "fixed"):
            raise ValueError(f"joint {j.attrib['name']}: type {kind!r} is not supported on the arm chain")
        origin = j.find("origin")
        axis = j.find("axis")
        limit = j.find("limit")
        chain.append(ChainJoint(
            name=j.attrib["name"], kind=kind,
            xyz=_floats(None if origin is None else origin.attrib.get("xyz"), "0 0 0"),
            rpy=_floats(None if origin is None else origin.attrib.get("rpy"), "0 0 0"),
            axis=_floats(None if axis is None else axis.attrib.get("xyz"), "1 0 0") if kind == "revolute"
            else (0.0, 0.0, 0.0),
            lower=float(limit.attrib["lower"]) if kind == "revolute" and limit is not None else 0.0,
            upper=float(limit.attrib["upper"]) if kind == "revolute" and limit is not None else 0.0,
        ))
        link = j.find("parent").attrib["link"]  # type: ignore[union-attr]
    chain.reverse()
    return chain


def _rpy_matrix(rpy: tuple[float, float, float]) -> torch.Tensor:
    """R = Rz(yaw) Ry(pitch) Rx(roll) (URDF convention), float64 (3, 3)."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return torch.tensor([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                         [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                         [-sp, cp * sr, cp * cr]], dtype=torch.float64)


def _axis_angle(axis: torch.Tensor, angle: torch.Tensor) -> torch.Tensor:
    """Rotation matrices (N, 3, 3) about a unit ``axis`` (3,) by ``angle`` (N,) (Rodrigues)."""
    x, y, z = axis.unbind()
    zero = torch.zeros((), dtype=axis.dtype, device=axis.device)
    k = torch.stack((torch.stack((zero, -z, y)), torch.stack((z, zero, -x)), torch.stack((-y, x, zero))))
    s, c = torch.sin(angle).view(-1, 1, 1), torch.cos(angle).view(-1, 1, 1)
    eye = torch.eye(3, dtype=axis.dtype, device=axis.device)
    return eye + s * k + (1.0 - c) * (k @ k)


class ArmKinematics:
    """The arm's revolute joints between the base body and the EE frame of a robot description: FK, geometric
    Jacobian, joint limits (A joints, ``robot.num_arm_joints``)."""

    def __init__(self, robot: RobotDescription, device: torch.device | str = "cpu", dtype: torch.dtype = torch.float32,
                 urdf_path: Path | str | None = None) -> None:
        """Read the chain of ``robot`` from ``robot.base_body`` to ``robot.ee_body`` and keep its constant transforms
        on ``device``.

        Args:
            robot: The robot description (joint and body names, its URDF).
            device: Torch device of every tensor.
            dtype: Floating-point type of every tensor.
            urdf_path: The robot file to read (default: ``robot.urdf_path``).

        Raises:
            ValueError: when the chain's revolute joints are not ``robot.arm_joints`` in that order.
        """
        self.robot = robot
        """The robot description the chain belongs to."""
        urdf_path = robot.urdf_path if urdf_path is None else urdf_path
        chain = read_chain(urdf_path, robot.base_body, robot.ee_body)
        names = tuple(j.name for j in chain if j.kind == "revolute")
        if names != robot.arm_joints:
            raise ValueError(f"arm chain joints {names} from {robot.base_body} to {robot.ee_body} in {urdf_path} "
                             f"differ from robot {robot.name!r}'s arm_joints {robot.arm_joints}")
        self.device = torch.device(device)
        self.dtype = dtype
        # Fold the fixed joints: each revolute joint gets one constant transform from the previous joint's frame
        # (or the base body) to its own frame; the fixed joints after the last one give the tool offset.
        self._origins: list[torch.Tensor] = []  # (4, 4) each, one per revolute joint
        self._axes: list[torch.Tensor] = []  # (3,) each
        pending = torch.eye(4, dtype=torch.float64)
        for j in chain:
            t = torch.eye(4, dtype=torch.float64)
            t[:3, :3] = _rpy_matrix(j.rpy)
            t[:3, 3] = torch.tensor(j.xyz, dtype=torch.float64)
            pending = pending @ t
            if j.kind == "revolute":
                self._origins.append(pending.to(device=self.device, dtype=dtype))
                axis = torch.tensor(j.axis, dtype=torch.float64)
                self._axes.append((axis / axis.norm()).to(device=self.device, dtype=dtype))
                pending = torch.eye(4, dtype=torch.float64)
        self._tool = pending.to(device=self.device, dtype=dtype)
        revolute = [j for j in chain if j.kind == "revolute"]
        self.lower = torch.tensor([j.lower for j in revolute], device=self.device, dtype=dtype)
        """(A,) lower joint limits [rad], policy order."""
        self.upper = torch.tensor([j.upper for j in revolute], device=self.device, dtype=dtype)
        """(A,) upper joint limits [rad], policy order."""

    def frames(self, q: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """Joint origins, joint axes and the EE position of configurations ``q`` (N, A), base frame.

        Returns:
            ``(origins (N, A, 3), axes (N, A, 3), ee (N, 3))`` [m], axes unit vectors.
        """
        q = q.to(device=self.device, dtype=self.dtype)
        n = q.shape[0]
        pose = torch.eye(4, device=self.device, dtype=self.dtype).expand(n, 4, 4)
        origins, axes = [], []
        for k, (origin, axis) in enumerate(zip(self._origins, self._axes, strict=True)):
            pose = pose @ origin
            origins.append(pose[:, :3, 3])
            axes.append(pose[:, :3, :3] @ axis)
            rot = torch.eye(4, device=self.device, dtype=self.dtype).repeat(n, 1, 1)
            rot[:, :3, :3] = _axis_angle(axis, q[:, k])
            pose = pose @ rot
        ee = (pose @ self._tool)[:, :3, 3]
        return torch.stack(origins, dim=1), torch.stack(axes, dim=1), ee

    def ee_position(self, q: torch.Tensor) -> torch.Tensor:
        """EE (``robot.ee_body``) position (N, 3) [m] in the base frame for joint angles ``q`` (N, A)."""
        return self.frames(q)[2]

    def jacobian(self, q: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Position Jacobian of the EE, d p_ee / d q (N, 3, A), and the EE position (N, 3), base frame.

        Column k of a revolute joint is axis_k x (p_ee - origin_k).
        """
        origins, axes, ee = self.frames(q)
        columns = torch.cross(axes, ee.unsqueeze(1) - origins, dim=-1)  # (N, A, 3)
        return columns.transpose(1, 2), ee


IK_PATH = "ik"
"""Name of an :class:`IKCfg` built alone in messages (``ik.tolerance``)."""


@dataclass(kw_only=True, frozen=True)
class IKCfg:
    """Damped-least-squares position IK on the arm chain."""

    damping: Annotated[float, Range(0.0, 10.0, low_open=True)] = 0.05
    """Damping lambda [m] of dq = J^T (J J^T + lambda^2 I)^-1 e."""
    max_step: Annotated[float, Range(0.0, math.pi, low_open=True)] = 0.2
    """Largest change of any joint per iteration [rad]."""
    tolerance: Annotated[float, Range(0.0, 1.0, low_open=True)] = 0.01
    """The solver has converged when the EE is this close to the goal [m]."""
    max_iters: Annotated[int, Range(1, 100000, integer=True)] = 200
    """Iterations of a full solve (the IK-failure check)."""
    iters_per_step: Annotated[int, Range(1, 100000, integer=True)] = 10
    """Iterations per 50 Hz control step (warm-started from the previous solution)."""

    def __post_init__(self) -> None:
        """Check the declared bounds (names ``ik.*``; left to the root inside ``deferred_checks``)."""
        check_config(self, IK_PATH, part=True)


def solve_ik(kin: ArmKinematics, goal: torch.Tensor, q0: torch.Tensor, cfg: IKCfg, iters: int | None = None,
             ) -> tuple[torch.Tensor, torch.Tensor]:
    """Damped least squares from ``q0`` towards EE position ``goal``, joint limits enforced after every step.

    Args:
        kin: The chain.
        goal: EE goals (N, 3) [m], base frame.
        q0: Start configurations (N, A) [rad], policy order.
        cfg: Solver settings.
        iters: Iterations (``cfg.max_iters`` when ``None``).

    Returns:
        ``(q (N, A), residual (N,))``: the last iterate and its EE distance to the goal [m].
    """
    q = q0.to(device=kin.device, dtype=kin.dtype).clamp(kin.lower, kin.upper)
    goal = goal.to(device=kin.device, dtype=kin.dtype)
    eye = torch.eye(3, device=kin.device, dtype=kin.dtype)
    for _ in range(cfg.max_iters if iters is None else iters):
        jac, ee = kin.jacobian(q)
        err = goal - ee  # (N, 3)
        jjt = jac @ jac.transpose(1, 2) + (cfg.damping ** 2) * eye
        dq = (jac.transpose(1, 2) @ torch.linalg.solve(jjt, err.unsqueeze(-1))).squeeze(-1)
        # Scale the whole step down so no joint moves more than max_step (keeps the direction)
        scale = (cfg.max_step / dq.abs().amax(dim=-1).clamp(min=1e-12)).clamp(max=1.0)
        q = (q + scale.unsqueeze(-1) * dq).clamp(kin.lower, kin.upper)
    residual = (goal - kin.ee_position(q)).norm(dim=-1)
    return q, residual


def ik_failure(kin: ArmKinematics, goal: torch.Tensor, q0: torch.Tensor, cfg: IKCfg,
               iters: int | None = None) -> tuple[torch.Tensor, torch.Tensor]:
    """The IK-failure rule: the solver, run from ``q0`` for ``iters`` (``cfg.max_iters``) iterations, ends farther
    than ``cfg.tolerance`` from ``goal`` (N, 3) [m], base frame.

    Returns:
        ``(failed (N,) bool, residual (N,) [m])``.
    """
    _, residual = solve_ik(kin, goal, q0, cfg, iters=iters)
    return residual > cfg.tolerance, residual
