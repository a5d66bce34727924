"""The two simulation backends side by side on the same states: stand heights, foot loads, the foot sensor.

    python -m legged_manip.bench.parity            # flat and rough ground, Newton on Warp's CPU device and MuJoCo C

Prints what ``docs/fidelity.md`` ("The MuJoCo C backend") quotes and what ``tests/sim/test_mujoco_backend.py``
bounds: the base height over the ground and the vertical foot loads after 2 s of zero actions from 0.45 m above the
ground at three places, and the emulated foot sensor at rest and at the landing of a settled stand dropped from 5 cm.
"""

from __future__ import annotations

import argparse
import math
from typing import Any

import numpy as np
import torch

from legged_manip.bench.env_step import pipeline_variants, variant_label
from legged_manip.cli import run_main
from legged_manip.robot import widow_go1
from legged_manip.sim.backends import build_sim
from legged_manip.sim.config import BACKENDS, CONTACT_PIPELINES, ContactCfg, SimCfg, TerrainCfg
from legged_manip.sim.mj_params import Difference, body_parameters, collision_pairs, compare_models, joint_parameters
from legged_manip.sim.mjcf import MujocoSimCfg, build_model

PLACES = ((0.0, 0.0), (1.5, -1.0), (-2.0, 2.3))
"""World xy [m] of the three standing robots."""
STAND_STEPS = 100
"""Policy steps of zero actions before reading (2 s)."""
TERRAINS = {"flat": TerrainCfg(kind="flat"), "rough": TerrainCfg(kind="rough", size=(8.0, 8.0))}
"""The grounds compared (a small rough field: the same noise as the task's, quicker to build)."""


def _default_joints(sim: Any, n: int) -> tuple[torch.Tensor, torch.Tensor]:
    r = sim.robot
    q = torch.tensor((*r.default_actuated_pos, r.finger_open, -r.finger_open)).repeat(n, 1)
    return q, torch.zeros(n, r.num_joints)


LOAD_WINDOW = 25
"""Policy steps (0.5 s) at the end of :func:`stand` over which the foot loads are averaged."""


def _contact(pipeline: str | None) -> ContactCfg:
    """The contact settings with ``pipeline`` (None: the default one)."""
    return ContactCfg() if pipeline is None else ContactCfg(pipeline=pipeline)


def stand(backend: str, terrain: str, pipeline: str | None = None) -> dict[str, torch.Tensor]:
    """Zero actions for 2 s from 0.45 m above the ground at :data:`PLACES`: ``height`` (3,) of the base over the
    ground under it at the end [m], ``loads`` (3, 4) the mean vertical contact force on each foot over the last
    :data:`LOAD_WINDOW` steps [N] (Newton's contacts on the heightfield chatter at one place, +30 % spikes about once a
    second, so one step's reading is not the stand's load) and ``peak`` (3,) the largest total load in that window.
    ``pipeline``: who finds Newton's contacts (:attr:`ContactCfg.pipeline`; None: the default; the MuJoCo C backend
    ignores it)."""
    sim = build_sim(SimCfg(num_envs=len(PLACES), terrain=TERRAINS[terrain], backend=backend,
                           contact=_contact(pipeline)))
    xy = torch.tensor(PLACES)
    z = sim.terrain_height(xy) + 0.45
    pose = torch.cat((xy, z[:, None], torch.tensor([0.0, 0.0, 0.0, 1.0]).repeat(len(PLACES), 1)), dim=1)
    q, qd = _default_joints(sim, len(PLACES))
    sim.reset_worlds(torch.ones(len(PLACES), dtype=torch.bool), pose, torch.zeros(len(PLACES), 6), q, qd)
    loads = []
    for step in range(STAND_STEPS):
        sim.step()
        if step >= STAND_STEPS - LOAD_WINDOW:
            loads.append(sim.foot_forces[..., 2].clone())
    window = torch.stack(loads)
    out = {"height": sim.root_pos[:, 2] - sim.terrain_height(sim.root_pos[:, :2]), "loads": window.mean(0),
           "peak": window.sum(-1).amax(0)}
    if hasattr(sim, "close"):
        sim.close()
    return out


def one_flat_world(backend: str, pipeline: str | None = None) -> Any:
    """The simulation of one world of ``backend`` on flat ground, as every comparison below builds it (``pipeline``:
    who finds Newton's contacts, :attr:`ContactCfg.pipeline`; None: the default)."""
    return build_sim(SimCfg(num_envs=1, terrain=TERRAINS["flat"], backend=backend, contact=_contact(pipeline)))


def _with_sim(sim_or_backend: Any, run: Any) -> Any:
    """``run(sim)`` on the given sim, or on :func:`one_flat_world` of the given backend name (closed after)."""
    if not isinstance(sim_or_backend, str):
        return run(sim_or_backend)
    sim = one_flat_world(sim_or_backend)
    try:
        return run(sim)
    finally:
        if hasattr(sim, "close"):
            sim.close()


def _reset_to_default(sim: Any, pose: torch.Tensor, vel: torch.Tensor, q: torch.Tensor | None = None,
                      qd: torch.Tensor | None = None) -> None:
    """Reset world 0 to ``pose`` / ``vel`` with joints ``q`` / ``qd`` (default: the default pose, at rest) and the
    actuated targets at the default pose (the finger servos keep their targets)."""
    dq, dqd = _default_joints(sim, 1)
    q = dq[0] if q is None else q
    qd = dqd[0] if qd is None else qd
    sim.reset_worlds(torch.tensor([True]), pose, vel, q[None], qd[None])
    sim.q_target[:] = sim.default_q


def landing(sim_or_backend: Any, steps: int = 25) -> dict[str, Any]:
    """One robot settled for 2 s on flat ground (from the default pose at its start height), lifted 5 cm and
    released: ``resting`` (the largest foot sensor reading before [N]), ``peak`` (4,) each foot's largest reading
    over ``steps`` policy steps after [N], and ``contact`` (all four feet on the ground at the end). Takes a sim of
    :func:`one_flat_world` or a backend name."""

    def run(sim: Any) -> dict[str, Any]:
        start = torch.tensor([[0.0, 0.0, sim.robot.init_base_height, 0.0, 0.0, 0.0, 1.0]])
        _reset_to_default(sim, start, torch.zeros(1, 6))
        for _ in range(STAND_STEPS):
            sim.step()
        resting = float(sim.foot_sensor_forces.norm(dim=-1).max())
        pose = torch.cat((sim.root_pos, sim.root_quat), dim=-1).clone()
        pose[:, 2] += 0.05
        sim.reset_worlds(torch.tensor([True]), pose, torch.zeros(1, 6), sim.joint_pos.clone(),
                         torch.zeros(1, sim.robot.num_joints))
        peak = torch.zeros(sim.robot.num_legs)
        for _ in range(steps):
            sim.step()
            peak = torch.maximum(peak, sim.foot_sensor_forces[0].norm(dim=-1))
        return {"resting": resting, "peak": peak, "contact": bool(sim.foot_contact().all())}

    return _with_sim(sim_or_backend, run)


AIR_HEIGHT = 1.5
"""Base height [m] of the in-air comparisons: no body reaches the ground within their steps."""
LIMIT_INSET = 0.05
"""How far inside its upper limit [rad or m] each actuated joint starts in :func:`into_limits`."""


def _air_pose(n: int) -> tuple[torch.Tensor, torch.Tensor]:
    """A tilted, spinning root pose high above the ground and its velocity (world frame)."""
    axis = torch.tensor([0.3, -0.5, 0.8]) / torch.tensor([0.3, -0.5, 0.8]).norm()
    quat = torch.cat((axis * math.sin(0.1), torch.tensor([math.cos(0.1)])))
    pose = torch.cat((torch.tensor([0.0, 0.0, AIR_HEIGHT]), quat)).repeat(n, 1)
    vel = torch.tensor([0.4, -0.1, 0.05, 0.3, -0.2, 0.6]).repeat(n, 1)
    return pose, vel


def _run_in_air(sim_or_backend: Any, q: torch.Tensor, qd: torch.Tensor, target: torch.Tensor,
                steps: int) -> torch.Tensor:
    """One world on flat ground, root at :func:`_air_pose`, joints at ``q`` / ``qd`` (20,), actuated targets
    ``target`` (18,), stepped ``steps`` policy steps: the joint positions after each step (steps, 20)."""

    def run(sim: Any) -> torch.Tensor:
        pose, vel = _air_pose(1)
        _reset_to_default(sim, pose, vel, q, qd)
        sim.q_target[:] = target
        out = []
        for _ in range(steps):
            sim.step()
            out.append(sim.joint_pos[0].clone())
        return torch.stack(out)

    return _with_sim(sim_or_backend, run)


def in_air(sim_or_backend: Any) -> torch.Tensor:
    """One policy step in the air from a set state (joints off their defaults, moving; targets elsewhere again):
    the joint positions after it (20,). The same inputs on both backends."""
    g = torch.Generator().manual_seed(7)
    robot = widow_go1()
    act = robot.num_actuated
    q = torch.tensor((*robot.default_actuated_pos, robot.finger_open, -robot.finger_open))
    q[:act] += 0.15 * torch.randn(act, generator=g)
    qd = torch.zeros(robot.num_joints)
    qd[:act] = torch.randn(act, generator=g)
    target = q[:act] + 0.3 * torch.randn(act, generator=g)
    return _run_in_air(sim_or_backend, q, qd, target, 1)[0]


def into_limits(sim_or_backend: Any, steps: int = 5) -> torch.Tensor:
    """Every leg joint :data:`LIMIT_INSET` inside its upper limit and every arm joint as far inside its lower limit,
    each moving at 3 rad/s towards it with its target 0.5 beyond it, in the air: the joint positions after each of
    ``steps`` policy steps (steps, 20). (The arm's upper limits together fold it onto itself: a self-collision, not a
    limit, so the arm goes to its lower ones; a joint without limits stays at its default.)"""
    robot = widow_go1()
    act = robot.num_actuated
    model = build_model(robot, MujocoSimCfg())
    q = torch.tensor((*robot.default_actuated_pos, robot.finger_open, -robot.finger_open))
    qd = torch.zeros(robot.num_joints)
    target = q[:act].clone()
    for i, name in enumerate(robot.actuated_joints):
        if not model.joint(name).limited[0]:
            continue
        side = 1.0 if name in robot.leg_joints else -1.0
        limit = float(model.joint(name).range[1 if side > 0 else 0])
        q[i], qd[i], target[i] = limit - side * LIMIT_INSET, side * 3.0, limit + side * 0.5
    return _run_in_air(sim_or_backend, q, qd, target, steps)


def parameter_differences(newton_sim: Any, mujoco_sim: Any, rtol: float = 0.02) -> list[Difference]:
    """The MuJoCo models of both backends' sims compared body by body and joint by joint
    (:func:`legged_manip.sim.mj_params.compare_models`, Newton's model first). Where Newton's collision pipeline
    finds the contacts, the pairs it tests (:meth:`WidowGo1Sim.collision_body_pairs`) stand for the collision
    pairs of Newton's MuJoCo model, whose ``contype`` / ``conaffinity`` bits nothing reads then."""
    diffs = compare_models(newton_sim.mujoco_model, mujoco_sim.mujoco_model, prefix_a=f"{newton_sim.robot.name}_",
                           rtol=rtol)
    if not newton_sim.newton_contacts:
        return diffs
    diffs = [d for d in diffs if d.item != "collision pairs"]
    ours, theirs = newton_sim.collision_body_pairs(), collision_pairs(mujoco_sim.mujoco_model)
    if ours != theirs:
        diffs.append(Difference("collision pairs", "only in one", sorted(ours - theirs), sorted(theirs - ours),
                                math.inf))
    return diffs


def parameter_table(sims: dict[str, Any]) -> str:
    """Markdown: per body its mass and principal moments in both backends' MuJoCo models and the largest relative
    difference of mass, COM and inertia; per joint its range, armature and limit softness; then every difference
    beyond 2 % (``sims``: one sim of each backend, Newton's under ``newton``)."""
    prefix = {"newton": f"{sims['newton'].robot.name}_", "mujoco": ""}
    bodies = {b: body_parameters(s.mujoco_model, prefix[b]) for b, s in sims.items()}
    joints = {b: joint_parameters(s.mujoco_model, prefix[b]) for b, s in sims.items()}
    lines = ["| body | mass [kg] | principal moments, Newton [kg m^2] | principal moments, MuJoCo C | largest "
             "difference of mass, COM, inertia |", "|---|---|---|---|---|"]
    for name, pn in bodies["newton"].items():
        pm = bodies["mujoco"][name]
        rel = max(float(abs(pn["mass"] - pm["mass"]) / pm["mass"]),
                  float(np.abs(pn["com"] - pm["com"]).max()) / max(float(np.abs(pm["com"]).max()), 1e-9),
                  float(np.abs(pn["inertia"] - pm["inertia"]).max() / np.abs(pm["inertia"]).max()))
        moments = [", ".join(f"{v:.3e}" for v in np.linalg.eigvalsh(p["inertia"])) for p in (pn, pm)]
        lines.append(f"| {name} | {float(pm['mass']):.4f} | {moments[0]} | {moments[1]} | {100 * rel:.2f} % |")
    lines += ["", "| joint | range [rad or m] | armature | limit solref, Newton / MuJoCo C | limit solimp |",
              "|---|---|---|---|---|"]
    for name, jn in joints["newton"].items():
        jm = joints["mujoco"][name]
        ref = [tuple(round(float(v), 4) for v in j["solref_limit"]) for j in (jn, jm)]
        lines.append(f"| {name} | {jn['range'][0]:+.3f} .. {jn['range'][1]:+.3f} | {float(jn['armature']):.3f} | "
                     f"{ref[0]} / {ref[1]} | {tuple(round(float(v), 4) for v in jm['solimp_limit'])} |")
    diffs = parameter_differences(sims["newton"], sims["mujoco"])
    lines += ["", "Differences beyond 2 % (bodies, joints, colliding geoms, solver options, collision pairs): "
              f"{len(diffs)}"]
    lines += [f"- {d.item}, {d.field}: Newton {d.a}, MuJoCo C {d.b}" for d in diffs]
    return "\n".join(lines)


def main() -> None:
    """Parse arguments, measure both backends, print the tables."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--backend", nargs="+", default=list(BACKENDS), choices=BACKENDS)
    parser.add_argument("--terrain", nargs="+", default=list(TERRAINS), choices=list(TERRAINS))
    parser.add_argument("--contact-pipeline", nargs="+", default=list(CONTACT_PIPELINES), choices=CONTACT_PIPELINES,
                        help="who finds the newton backend's contacts in the stand table, a row each")
    args = parser.parse_args()
    if set(args.backend) == set(BACKENDS):
        sims = {b: one_flat_world(b) for b in BACKENDS}
        print(parameter_table(sims), "\n", flush=True)
        air = {b: in_air(s) for b, s in sims.items()}
        limit = {b: into_limits(s) for b, s in sims.items()}
        print("| comparison, the same state in both | largest joint difference [rad] |\n|---|---|")
        print(f"| one policy step in the air | {float((air['newton'] - air['mujoco']).abs().max()):.4f} |")
        print(f"| five policy steps into the joint limits | "
              f"{float((limit['newton'] - limit['mujoco']).abs().max()):.4f} |\n", flush=True)
        for s in sims.values():
            if hasattr(s, "close"):
                s.close()
    print("| backend | ground | base height over the ground [m] | mean foot loads FR, FL, RR, RL over the last 0.5 s "
          "[N] (first place) | largest total load in that 0.5 s, per place [N] |")
    print("|---|---|---|---|---|")
    variants = pipeline_variants(args.backend, args.contact_pipeline)
    for terrain in args.terrain:
        for backend, pipeline in variants:
            r = stand(backend, terrain, pipeline)
            heights = ", ".join(f"{v:.4f}" for v in r["height"].tolist())
            loads = ", ".join(f"{v:.2f}" for v in r["loads"][0].tolist())
            peaks = ", ".join(f"{v:.1f}" for v in r["peak"].tolist())
            print(f"| {variant_label(backend, pipeline)} | {terrain} | {heights} | {loads} | {peaks} |", flush=True)
    print("\n| backend | foot sensor at rest [N] | peak at a 5 cm drop, per foot [N] |\n|---|---|---|")
    for backend in args.backend:
        r = landing(backend)
        print(f"| {backend} | {r['resting']:.4f} | {', '.join(f'{v:.2f}' for v in r['peak'].tolist())} |",
              flush=True)


if __name__ == "__main__":
    run_main(main)
