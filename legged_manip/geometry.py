"""The robot's collision primitives as the simulator has them, coloured legs against arm, for drawing.

The MuJoCo model of :func:`legged_manip.sim.mjcf.build_spec` holds the URDF's collision geometry (boxes, cylinders,
spheres; no meshes) on the bodies that remain once fixed joints are collapsed, the bodies (and names) of both
simulation backends' ``body_names``. :func:`color_robot` paints the arm (every link from the arm's base link on) in
:data:`ARM_RGBA` and the rest (trunk and legs) in :data:`LEG_RGBA`; :func:`robot_primitives` lists the geometry per
body, in the body's frame, for the rerun recording (``legged_manip.recorder``). The rendered video
(``legged_manip.rendering``) draws the same coloured model.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from legged_manip.robot import RobotDescription
from legged_manip.sim.mjcf import MujocoSimCfg, build_spec

LEG_RGBA = (0.22, 0.42, 0.86, 1.0)
"""Colour of the trunk and the legs (RGBA in [0, 1])."""
ARM_RGBA = (0.96, 0.55, 0.12, 1.0)
"""Colour of the arm and gripper."""
PRIMITIVE_KINDS = {mujoco.mjtGeom.mjGEOM_BOX: "box", mujoco.mjtGeom.mjGEOM_CYLINDER: "cylinder",
                   mujoco.mjtGeom.mjGEOM_SPHERE: "sphere", mujoco.mjtGeom.mjGEOM_CAPSULE: "capsule"}
"""MuJoCo geom types a robot file may use, and their names here."""


@dataclass(frozen=True)
class Primitive:
    """One collision primitive of a body, in that body's frame."""

    body: str
    """Body name (one of the simulator's ``body_names``)."""
    kind: str
    """``box``, ``cylinder``, ``sphere`` or ``capsule``."""
    size: tuple[float, ...]
    """Box: half extents (x, y, z) [m]; cylinder and capsule: (radius, half length) [m], along the local z axis;
    sphere: (radius,) [m]."""
    pos: tuple[float, float, float]
    """Centre in the body frame [m]."""
    quat: tuple[float, float, float, float]
    """Orientation in the body frame, quaternion xyzw."""
    rgba: tuple[float, float, float, float]
    """Colour, RGBA in [0, 1]."""


def arm_bodies(spec: mujoco.MjSpec, robot: RobotDescription) -> set[str]:
    """Names of the arm's bodies in ``spec`` (before fixed joints are fused): the subtree of the body that carries
    the first arm joint, plus the joint-less links between it and the base (the arm's base link)."""
    top = spec.joint(robot.arm_joints[0]).parent
    while top.parent is not None and top.parent.name not in (robot.base_body, "world") and not top.parent.joints:
        top = top.parent
    names, stack = set(), [top]
    while stack:
        body = stack.pop()
        names.add(body.name)
        stack.extend(body.bodies)
    return names


def color_robot(spec: mujoco.MjSpec, robot: RobotDescription) -> None:
    """Paint every geom of the robot in ``spec``: :data:`ARM_RGBA` on the arm's bodies, :data:`LEG_RGBA` elsewhere
    (the world body's geoms, the ground, are left alone)."""
    arm = arm_bodies(spec, robot)
    for body in spec.bodies:
        if body.name == "world":
            continue
        for geom in body.geoms:
            geom.rgba = ARM_RGBA if body.name in arm else LEG_RGBA
            geom.material = ""


def colored_spec(robot: RobotDescription, cfg: MujocoSimCfg | None = None) -> mujoco.MjSpec:
    """:func:`~legged_manip.sim.mjcf.build_spec` of ``robot`` with :func:`color_robot` applied."""
    spec = build_spec(robot, cfg or MujocoSimCfg())
    color_robot(spec, robot)
    return spec


def robot_primitives(robot: RobotDescription) -> list[Primitive]:
    """Every collision primitive of ``robot``, per body of the collapsed model, in body frames.

    Raises:
        ValueError: when the robot file holds a geom that is no box, cylinder, capsule or sphere (a mesh).
    """
    m = colored_spec(robot).compile()
    out = []
    for g in range(m.ngeom):
        body = int(m.geom_bodyid[g])
        if body == 0:
            continue  # the ground
        kind = PRIMITIVE_KINDS.get(mujoco.mjtGeom(int(m.geom_type[g])))
        if kind is None:
            raise ValueError(f"{robot.urdf_path}: geom {g} of body {m.body(body).name!r} is a "
                             f"{mujoco.mjtGeom(int(m.geom_type[g])).name}, not a box, cylinder, capsule or sphere")
        n = {"box": 3, "sphere": 1}.get(kind, 2)
        w, x, y, z = (float(v) for v in m.geom_quat[g])
        out.append(Primitive(body=m.body(body).name, kind=kind, size=tuple(float(v) for v in m.geom_size[g, :n]),
                             pos=tuple(float(v) for v in m.geom_pos[g]), quat=(x, y, z, w),
                             rgba=tuple(float(v) for v in m.geom_rgba[g])))
    return out


def rgba_u8(rgba: tuple[float, ...]) -> np.ndarray:
    """An RGBA colour in [0, 1] as 0-255 integers."""
    return np.round(255.0 * np.asarray(rgba)).astype(np.uint8)


__all__ = ["ARM_RGBA", "LEG_RGBA", "Primitive", "arm_bodies", "color_robot", "colored_spec", "rgba_u8",
           "robot_primitives"]
