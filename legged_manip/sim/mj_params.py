"""The physical parameters of a MuJoCo model, body by body and joint by joint, and their differences between two
models: how the parity command (``python -m legged_manip.bench.parity``) and the tests check that the Newton
simulator (whose MuJoCo-Warp steps Newton's conversion of the robot) and the MuJoCo C backend simulate one robot.

Names are compared without a model's prefix (Newton prefixes every body and joint with the articulation's label,
``widow_go1_``); geoms are compared per body as the sorted list of their collision properties, since the two
models name them differently. Imports mujoco and numpy only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

BODY_FIELDS = ("mass", "com", "inertia")
"""What :func:`body_parameters` gives a body: mass [kg], COM (3,) [m] and full inertia (3, 3) about it [kg m^2], in
the body frame."""
JOINT_FIELDS = ("armature", "damping", "frictionloss", "stiffness", "range", "limited", "solref_limit",
                "solimp_limit", "margin")
"""What :func:`joint_parameters` gives a (hinge or slide) joint."""
GEOM_FIELDS = ("type", "size", "friction", "solref", "solimp", "solmix", "condim", "priority", "margin")
"""What :func:`geom_parameters` gives a colliding geom. Not its ``gap``: contacts beyond zero distance carry no force
(both backends' margin is 0), and the two pass the detection distance differently (Newton's per-shape gap is the
pair's; MuJoCo C adds the two geoms' halves)."""
SIZE_USED = {int(mujoco.mjtGeom.mjGEOM_PLANE): 0, int(mujoco.mjtGeom.mjGEOM_HFIELD): 2,
             int(mujoco.mjtGeom.mjGEOM_SPHERE): 1, int(mujoco.mjtGeom.mjGEOM_CAPSULE): 2,
             int(mujoco.mjtGeom.mjGEOM_ELLIPSOID): 3, int(mujoco.mjtGeom.mjGEOM_CYLINDER): 2,
             int(mujoco.mjtGeom.mjGEOM_BOX): 3}
"""The entries of ``geom_size`` that shape each geom type (a plane's draw it only; a heightfield's elevation scale
depends on how its data are normalized, which the two backends do differently)."""
OPTION_FIELDS = ("iterations", "ls_iterations", "tolerance", "ls_tolerance", "cone", "solver", "impratio",
                 "noslip_iterations", "disableflags", "enableflags")
"""The solver options :func:`compare_models` checks (not the integrator nor the timestep: the MuJoCo C backend
integrates with Euler so that its PD is explicit, and Newton passes its step at run time)."""


def _name(model: mujoco.MjModel, obj: mujoco.mjtObj, index: int, prefix: str) -> str:
    name = mujoco.mj_id2name(model, obj, index) or f"#{index}"
    return name.removeprefix(prefix)


def full_inertia(model: mujoco.MjModel, body: int) -> np.ndarray:
    """Body ``body``'s inertia tensor about its COM in the body frame: R(iquat) diag(inertia) R^T."""
    rot = np.empty(9)
    mujoco.mju_quat2Mat(rot, model.body_iquat[body])
    rot = rot.reshape(3, 3)
    return rot @ np.diag(model.body_inertia[body]) @ rot.T


def body_parameters(model: mujoco.MjModel, prefix: str = "") -> dict[str, dict[str, np.ndarray]]:
    """Every body but the world's: :data:`BODY_FIELDS`, keyed by name less ``prefix``."""
    return {_name(model, mujoco.mjtObj.mjOBJ_BODY, b, prefix): {
        "mass": np.array(model.body_mass[b]), "com": model.body_ipos[b].copy(), "inertia": full_inertia(model, b)}
        for b in range(1, model.nbody)}


def joint_parameters(model: mujoco.MjModel, prefix: str = "") -> dict[str, dict[str, np.ndarray]]:
    """Every hinge and slide joint: :data:`JOINT_FIELDS` (of its one dof), keyed by name less ``prefix``."""
    out = {}
    for j in range(model.njnt):
        if int(model.jnt_type[j]) not in (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE)):
            continue
        dof = model.jnt_dofadr[j]
        out[_name(model, mujoco.mjtObj.mjOBJ_JOINT, j, prefix)] = {
            "armature": np.array(model.dof_armature[dof]), "damping": np.array(model.dof_damping[dof]),
            "frictionloss": np.array(model.dof_frictionloss[dof]), "stiffness": np.array(model.jnt_stiffness[j]),
            "range": model.jnt_range[j].copy(), "limited": np.array(float(model.jnt_limited[j])),
            "solref_limit": model.jnt_solref[j].copy(), "solimp_limit": model.jnt_solimp[j].copy(),
            "margin": np.array(model.jnt_margin[j])}
    return out


def geom_parameters(model: mujoco.MjModel, prefix: str = "") -> dict[str, list[tuple[float, ...]]]:
    """The colliding geoms (``contype`` or ``conaffinity`` set) of every body, world included: per body name, the
    sorted list of their :data:`GEOM_FIELDS` flattened into tuples rounded to 6 significant digits."""
    out: dict[str, list[tuple[float, ...]]] = {}
    for g in range(model.ngeom):
        if not (model.geom_contype[g] or model.geom_conaffinity[g]):
            continue
        body = "world" if model.geom_bodyid[g] == 0 else _name(
            model, mujoco.mjtObj.mjOBJ_BODY, model.geom_bodyid[g], prefix)
        geom_type = int(model.geom_type[g])
        size = model.geom_size[g][:SIZE_USED.get(geom_type, 3)]
        values = [geom_type, *size, *model.geom_friction[g], *model.geom_solref[g], *model.geom_solimp[g],
                  model.geom_solmix[g], model.geom_condim[g], model.geom_priority[g], model.geom_margin[g]]
        out.setdefault(body, []).append(tuple(float(f"{v:.6g}") for v in values))
    return {body: sorted(rows) for body, rows in out.items()}


def collision_pairs(model: mujoco.MjModel, prefix: str = "") -> set[tuple[str, str]]:
    """The body pairs (sorted names) MuJoCo's collision filter lets touch: two geoms of different weld groups whose
    ``contype`` / ``conaffinity`` match, not a parent and its child (unless the model disables that filter), not in
    the model's exclude list. The world is ``"world"``."""
    weld = model.body_weldid
    parent = model.body_parentid
    filter_parent = not model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_FILTERPARENT
    excluded = {frozenset((int(a), int(b))) for a, b in (
        ((sig >> 16) - 1, (sig & 0xFFFF) - 1) for sig in model.exclude_signature)}
    names = ["world"] + [_name(model, mujoco.mjtObj.mjOBJ_BODY, b, prefix) for b in range(1, model.nbody)]
    pairs = set()
    for g1 in range(model.ngeom):
        for g2 in range(g1 + 1, model.ngeom):
            b1, b2 = int(model.geom_bodyid[g1]), int(model.geom_bodyid[g2])
            w1, w2 = int(weld[b1]), int(weld[b2])
            if w1 == w2:
                continue
            if filter_parent and w1 and w2 and (w1 == weld[parent[w2]] or w2 == weld[parent[w1]]):
                continue
            if frozenset((b1, b2)) in excluded or frozenset((w1, w2)) in excluded:
                continue
            if not (model.geom_contype[g1] & model.geom_conaffinity[g2]
                    or model.geom_contype[g2] & model.geom_conaffinity[g1]):
                continue
            pairs.add(tuple(sorted((names[b1], names[b2]))))
    return pairs


@dataclass(frozen=True)
class Difference:
    """One parameter that differs between two models beyond the tolerance."""

    item: str
    """``body <name>``, ``joint <name>``, ``geoms of <name>`` or ``collision pairs``."""
    field: str
    a: Any
    b: Any
    rel: float
    """Largest relative difference (inf for a missing item or a count mismatch)."""


def _rel(a: np.ndarray, b: np.ndarray, floor: float) -> float:
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    if a.shape != b.shape:
        return math.inf
    scale = np.maximum(np.maximum(np.abs(a), np.abs(b)), floor)
    return float(np.max(np.abs(a - b) / scale)) if a.size else 0.0


def compare_models(a: mujoco.MjModel, b: mujoco.MjModel, prefix_a: str = "", prefix_b: str = "",
                   rtol: float = 0.02) -> list[Difference]:
    """Every parameter of :func:`body_parameters`, :func:`joint_parameters`, :func:`geom_parameters` and
    :func:`collision_pairs` that differs between models ``a`` and ``b`` by more than ``rtol`` relative to the larger
    magnitude (1e-9 floor, so exact zeros compare exactly); an inertia by its largest entry relative to its largest
    principal moment. An empty list: the two models simulate the same robot, as far as these parameters go."""
    out: list[Difference] = []
    for label, params_a, params_b in (("body", body_parameters(a, prefix_a), body_parameters(b, prefix_b)),
                                      ("joint", joint_parameters(a, prefix_a), joint_parameters(b, prefix_b))):
        for name in sorted(set(params_a) | set(params_b)):
            if name not in params_a or name not in params_b:
                out.append(Difference(f"{label} {name}", "present", name in params_a, name in params_b, math.inf))
                continue
            for field, va in params_a[name].items():
                vb = params_b[name][field]
                floor = max(float(np.abs(va).max()), float(np.abs(vb).max()), 1e-9) if field == "inertia" else 1e-9
                rel = _rel(va, vb, floor)
                if rel > rtol:
                    out.append(Difference(f"{label} {name}", field, va, vb, rel))
    geoms_a, geoms_b = geom_parameters(a, prefix_a), geom_parameters(b, prefix_b)
    for body in sorted(set(geoms_a) | set(geoms_b)):
        ga, gb = geoms_a.get(body, []), geoms_b.get(body, [])
        rel = math.inf if len(ga) != len(gb) else max(
            (_rel(np.array(x), np.array(y), 1e-9) for x, y in zip(ga, gb, strict=True)), default=0.0)
        if rel > rtol:
            out.append(Difference(f"geoms of {body}", ", ".join(GEOM_FIELDS), ga, gb, rel))
    for field in OPTION_FIELDS:
        va = np.asarray(getattr(a.opt, field), dtype=np.float64)
        vb = np.asarray(getattr(b.opt, field), dtype=np.float64)
        rel = _rel(va, vb, 1e-9)
        if rel > rtol:
            out.append(Difference("option", field, va, vb, rel))
    pairs_a, pairs_b = collision_pairs(a, prefix_a), collision_pairs(b, prefix_b)
    if pairs_a != pairs_b:
        out.append(Difference("collision pairs", "only in one", sorted(pairs_a - pairs_b), sorted(pairs_b - pairs_a),
                              math.inf))
    return out


__all__ = ["BODY_FIELDS", "GEOM_FIELDS", "JOINT_FIELDS", "OPTION_FIELDS", "SIZE_USED", "Difference",
           "body_parameters", "collision_pairs", "compare_models", "full_inertia", "geom_parameters",
           "joint_parameters"]
