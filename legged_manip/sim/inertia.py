"""Rigid-body inertia bookkeeping shared by the simulation backends: a URDF's links fused across its fixed joints,
and point masses added to a body.

:func:`fused_mass_properties` is what both simulators must give each moving body of the robot file: every link
joined to it by fixed joints merged in with the parallel-axis theorem about the merged centre of mass (MuJoCo's
``fusestatic`` does this; Newton 1.8.0's ``collapse_fixed_joints`` does not re-centre the sum, so the Newton
simulator hands its builder these values instead).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np


@dataclass(frozen=True)
class MassProperties:
    """A rigid body's mass [kg], centre of mass (3,) [m] and inertia (3, 3) about it [kg m^2], in its body frame."""

    mass: float
    com: np.ndarray
    inertia: np.ndarray

    @property
    def principal_moments(self) -> np.ndarray:
        """The inertia's eigenvalues, ascending (3,)."""
        return np.linalg.eigvalsh(self.inertia)


def rpy_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """The URDF's rotation of fixed-axis roll, pitch, yaw: Rz(yaw) Ry(pitch) Rx(roll)."""
    cr, sr, cp, sp, cy, sy = (math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch), math.cos(yaw),
                              math.sin(yaw))
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def _origin(element: ET.Element | None) -> tuple[np.ndarray, np.ndarray]:
    """(rotation (3, 3), translation (3,)) of a URDF ``<origin>`` (identity when absent)."""
    if element is None:
        return np.eye(3), np.zeros(3)
    xyz = np.array([float(v) for v in element.get("xyz", "0 0 0").split()])
    rpy = [float(v) for v in element.get("rpy", "0 0 0").split()]
    return rpy_matrix(*rpy), xyz


def merge(parent: MassProperties, child: MassProperties, rotation: np.ndarray,
          translation: np.ndarray) -> MassProperties:
    """``child`` (given in its own frame, placed at ``rotation``, ``translation`` in the parent's frame) merged into
    ``parent``: masses add, the COM is the mass-weighted mean, both inertias move to it (parallel-axis theorem)."""
    child_com = rotation @ child.com + translation
    child_inertia = rotation @ child.inertia @ rotation.T
    mass = parent.mass + child.mass
    com = (parent.mass * parent.com + child.mass * child_com) / mass if mass > 0.0 else parent.com.copy()
    inertia = (parent.inertia + parent.mass * parallel_axis(parent.com - com)
               + child_inertia + child.mass * parallel_axis(child_com - com))
    return MassProperties(mass, com, inertia)


def link_mass_properties(urdf: str | Path) -> dict[str, MassProperties]:
    """Each link's own ``<inertial>`` of a URDF, in the link frame (a link without one: zero mass)."""
    root = ET.parse(urdf).getroot()
    out = {}
    for link in root.findall("link"):
        inertial = link.find("inertial")
        if inertial is None:
            out[link.get("name")] = MassProperties(0.0, np.zeros(3), np.zeros((3, 3)))
            continue
        rotation, com = _origin(inertial.find("origin"))
        mass = float(inertial.find("mass").get("value"))
        a = {k: float(inertial.find("inertia").get(k, "0")) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
        tensor = np.array([[a["ixx"], a["ixy"], a["ixz"]], [a["ixy"], a["iyy"], a["iyz"]],
                           [a["ixz"], a["iyz"], a["izz"]]])
        out[link.get("name")] = MassProperties(mass, com, rotation @ tensor @ rotation.T)
    return out


def fused_mass_properties(urdf: str | Path) -> dict[str, MassProperties]:
    """The mass properties of every body that remains when a URDF's fixed joints are collapsed, keyed by the name
    of the link that keeps its frame (the root link and every child of a moving joint), in that link's frame.

    Raises:
        ValueError: when a link has two parent joints (the file is not a tree).
    """
    root = ET.parse(urdf).getroot()
    links = link_mass_properties(urdf)
    parent_joint: dict[str, ET.Element] = {}
    for joint in root.findall("joint"):
        child = joint.find("child").get("link")
        if child in parent_joint:
            raise ValueError(f"{urdf}: link {child!r} has two parent joints")
        parent_joint[child] = joint

    def keeper(link: str) -> tuple[str, np.ndarray, np.ndarray]:
        """The body ``link`` fuses into and ``link``'s frame in it (rotation, translation)."""
        rotation, translation = np.eye(3), np.zeros(3)
        while link in parent_joint and parent_joint[link].get("type") == "fixed":
            joint = parent_joint[link]
            r, t = _origin(joint.find("origin"))
            rotation, translation = r @ rotation, r @ translation + t
            link = joint.find("parent").get("link")
        return link, rotation, translation

    bodies = {name: props for name, props in links.items() if keeper(name)[0] == name}
    for name, props in links.items():
        body, rotation, translation = keeper(name)
        if body != name:
            bodies[body] = merge(bodies[body], props, rotation, translation)
    return bodies


def add_point_masses(mass: float, com: np.ndarray, inertia: np.ndarray, points: list[tuple[float, np.ndarray]],
                     shift_only_second: bool = False) -> tuple[float, np.ndarray, np.ndarray]:
    """Add point masses to a body (mass, COM, inertia about the COM), in the body frame.

    ``points`` are ``(m, p)`` pairs. With ``shift_only_second``, the second pair ``(m, d)`` is not a new mass but
    moves mass ``m`` already in the body by ``d`` (its COM moves by m d / total; inertia is kept).
    """
    total, moment = mass, mass * com
    new_inertia = inertia.copy()
    added = points[:1] if shift_only_second else points
    for m, p in added:
        total += m
        moment = moment + m * p
    new_com = moment / total
    if shift_only_second:
        m_moved, d = points[1]
        new_com = new_com + m_moved * d / total
    # Parallel-axis terms of the original body and of every added point about the new COM.
    d0 = com - new_com
    new_inertia = inertia + mass * parallel_axis(d0)
    for m, p in added:
        if m != 0.0:
            new_inertia = new_inertia + m * parallel_axis(p - new_com)
    w = np.linalg.eigvalsh(new_inertia)
    if w.min() <= 0.0:  # a negative added mass can leave a tensor that is no inertia; keep the original then
        new_inertia = inertia
    return total, new_com, new_inertia


def parallel_axis(d: np.ndarray) -> np.ndarray:
    """Inertia of a unit point mass at offset ``d`` from the reference point: |d|^2 I - d d^T."""
    return d @ d * np.eye(3) - np.outer(d, d)


__all__ = ["MassProperties", "add_point_masses", "fused_mass_properties", "link_mass_properties", "merge",
           "parallel_axis", "rpy_matrix"]
