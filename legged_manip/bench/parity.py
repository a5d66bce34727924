"""The two simulation backends side by side on the same states: stand heights, foot loads, the foot sensor.

    python -m legged_manip.bench.parity            # flat and rough ground, Newton on Warp's CPU device and MuJoCo C

Prints what ``docs/fidelity.md`` ("The MuJoCo C backend") quotes and what ``tests/sim/test_mujoco_backend.py``
bounds: the base height over the ground and the vertical foot loads after 2 s of zero actions from 0.45 m above the
ground at three places, and the emulated foot sensor at rest and at the landing of a settled stand dropped from 5 cm.
"""

from __future__ import annotations

import argparse
from typing import Any

import torch

from legged_manip.cli import run_main
from legged_manip.sim.backends import build_sim
from legged_manip.sim.config import BACKENDS, SimCfg, TerrainCfg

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


def stand(backend: str, terrain: str) -> dict[str, torch.Tensor]:
    """Zero actions for 2 s from 0.45 m above the ground at :data:`PLACES`: ``height`` (3,) of the base over the
    ground under it [m] and ``loads`` (3, 4) vertical contact force on each foot [N]."""
    sim = build_sim(SimCfg(num_envs=len(PLACES), terrain=TERRAINS[terrain], backend=backend))
    xy = torch.tensor(PLACES)
    z = sim.terrain_height(xy) + 0.45
    pose = torch.cat((xy, z[:, None], torch.tensor([0.0, 0.0, 0.0, 1.0]).repeat(len(PLACES), 1)), dim=1)
    q, qd = _default_joints(sim, len(PLACES))
    sim.reset_worlds(torch.ones(len(PLACES), dtype=torch.bool), pose, torch.zeros(len(PLACES), 6), q, qd)
    for _ in range(STAND_STEPS):
        sim.step()
    out = {"height": sim.root_pos[:, 2] - sim.terrain_height(sim.root_pos[:, :2]),
           "loads": sim.foot_forces[..., 2].clone()}
    if hasattr(sim, "close"):
        sim.close()
    return out


def landing(backend: str, steps: int = 25) -> dict[str, Any]:
    """One robot settled for 2 s on flat ground, lifted 5 cm and released: ``resting`` (the largest foot sensor
    reading before [N]), ``peak`` (4,) each foot's largest reading over ``steps`` policy steps after [N], and
    ``contact`` (all four feet on the ground at the end)."""
    sim = build_sim(SimCfg(num_envs=1, terrain=TERRAINS["flat"], backend=backend))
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
    out = {"resting": resting, "peak": peak, "contact": bool(sim.foot_contact().all())}
    if hasattr(sim, "close"):
        sim.close()
    return out


def main() -> None:
    """Parse arguments, measure both backends, print the tables."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--backend", nargs="+", default=list(BACKENDS), choices=BACKENDS)
    parser.add_argument("--terrain", nargs="+", default=list(TERRAINS), choices=list(TERRAINS))
    args = parser.parse_args()
    print("| backend | ground | base height over the ground [m] | foot loads FR, FL, RR, RL [N] (first place) |")
    print("|---|---|---|---|")
    for terrain in args.terrain:
        for backend in args.backend:
            r = stand(backend, terrain)
            heights = ", ".join(f"{v:.4f}" for v in r["height"].tolist())
            loads = ", ".join(f"{v:.2f}" for v in r["loads"][0].tolist())
            print(f"| {backend} | {terrain} | {heights} | {loads} |", flush=True)
    print("\n| backend | foot sensor at rest [N] | peak at a 5 cm drop, per foot [N] |\n|---|---|---|")
    for backend in args.backend:
        r = landing(backend)
        print(f"| {backend} | {r['resting']:.4f} | {', '.join(f'{v:.2f}' for v in r['peak'].tolist())} |",
              flush=True)


if __name__ == "__main__":
    run_main(main)
