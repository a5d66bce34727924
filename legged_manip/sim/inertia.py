"""Rigid-body inertia bookkeeping shared by the simulation backends: point masses added to a body."""

from __future__ import annotations

import numpy as np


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



__all__ = ["add_point_masses", "parallel_axis"]
