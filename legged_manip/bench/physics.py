"""Physics throughput of the simulation core: env-steps/s (one env-step = one policy step = 4 physics substeps).

Usage::

    python -m legged_manip.bench.physics --device cuda:0 --envs 1024 4096 8192 16384 --terrain flat rough
    python -m legged_manip.bench.physics --backend newton mujoco --envs 16 64 256       # on the CPU
    python -m legged_manip.bench.physics --backend mujoco --workers 2 --rollout-threads 1 2 --envs 64

Prints one row per (backend, terrain, envs, graph) with env-steps/s, contacts per world and GPU memory.
"""

from __future__ import annotations

import argparse
import time

import torch

from legged_manip.cli import run_main
from legged_manip.sim.backends import build_sim
from legged_manip.sim.config import TERRAIN_KINDS, SimCfg, TerrainCfg
from legged_manip.sim.simulator import ROOT_COORDS, ROOT_POS, WidowGo1Sim


def sync(device: str) -> None:
    """Wait for the device's queued work (a no-op on the CPU)."""
    if device.startswith("cuda"):
        torch.cuda.synchronize()


def measure(num_envs: int, device: str, terrain: str, graph: bool, steps: int, warmup: int,
            backend: str = "newton", workers: int = 1) -> dict[str, float]:
    """Build a simulation of ``backend`` (``newton`` or ``mujoco``, the latter with ``workers`` processes) and time
    ``steps`` policy steps after ``warmup`` steps; returns the figures."""
    if device.startswith("cuda"):
        torch.cuda.reset_peak_memory_stats()
    cfg = SimCfg(num_envs=num_envs, device=device, terrain=TerrainCfg(kind=terrain), use_cuda_graph=graph,
                 backend=backend, num_workers=workers)
    t0 = time.perf_counter()
    sim = build_sim(cfg)
    build_s = time.perf_counter() - t0
    g = torch.Generator(device=sim.device).manual_seed(0)
    for _ in range(warmup):
        sim.step()
    sync(device)
    t0 = time.perf_counter()
    for i in range(steps):
        if i % 10 == 0:  # small random target changes keep the robots moving
            sim.q_target.copy_(sim.default_q + 0.1 * torch.randn(sim.q_target.shape, generator=g, device=sim.device))
        sim.step()
    sync(device)
    dt = time.perf_counter() - t0
    contacts = float(sim.contact_count()) / num_envs
    mem = torch.cuda.max_memory_allocated() / 2**20 if device.startswith("cuda") else float("nan")
    if hasattr(sim, "close"):
        sim.close()
    return {"env_steps_per_s": num_envs * steps / dt, "contacts_per_world": contacts, "build_s": build_s,
            "torch_mem_mib": mem, "overflows": float(sim.overflow_count)}


def measure_rollout(num_envs: int, terrain: str, threads: int, steps: int, warmup: int) -> dict[str, float]:
    """The ceiling of any MuJoCo C backend on this machine: MuJoCo's own threaded ``rollout`` (C++ threads, no
    Python per world, nothing read back but the state) steps the ``mujoco`` backend's worlds, each policy step one
    rollout of ``substeps`` physics steps from the last one's final state, under the same random targets as
    :func:`measure`. The backend's views are not updated, so this is physics alone. Also returns the contacts per
    world of the final states (what the physics timed had to resolve)."""
    import mujoco
    import numpy as np
    from mujoco import rollout

    sim = build_sim(SimCfg(num_envs=num_envs, device="cpu", terrain=TerrainCfg(kind=terrain), backend="mujoco",
                           num_workers=1))
    for _ in range(warmup):
        sim.step()
    chunk = sim._chunks._local
    models = [chunk.models[w] for w in chunk.worlds]
    datas = [chunk.datas[w] for w in chunk.worlds]
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state = np.empty((num_envs, mujoco.mj_stateSize(models[0], spec)))
    for k, (m, d) in enumerate(zip(models, datas, strict=True)):
        mujoco.mj_getState(m, d, state[k], spec)
    ctrl = np.stack([d.ctrl.copy() for d in datas])[:, None, :].repeat(sim.cfg.substeps, axis=1)
    act = chunk.io.act_idx
    g = torch.Generator().manual_seed(0)
    scratch = [mujoco.MjData(models[0]) for _ in range(threads)]
    with rollout.Rollout(nthread=threads) as pool:
        t0 = time.perf_counter()
        for i in range(steps):
            if i % 10 == 0:
                targets = sim.default_q + 0.1 * torch.randn(sim.q_target.shape, generator=g)
                ctrl[:, :, act] = targets.double().numpy()[:, None, :]
            out, _ = pool.rollout(models, scratch, state, ctrl)
            state = out[:, -1]
        dt = time.perf_counter() - t0
    d = scratch[0]
    contacts = 0
    for k, m in enumerate(models):
        mujoco.mj_setState(m, d, state[k], spec)
        mujoco.mj_forward(m, d)
        contacts += d.ncon
    sim.close()
    return {"env_steps_per_s": num_envs * steps / dt, "contacts_per_world": contacts / num_envs}


def random_target_run(device: str, graph: bool, num_envs: int = 64, steps: int = 25,
                      perturbation: float = 0.0) -> dict[str, torch.Tensor]:
    """``steps`` policy steps of ``num_envs`` worlds on rough ground towards seeded random targets, with the CUDA
    graph or the eager physics path, the leg and arm joints of the start state moved by ``perturbation`` [rad].

    Returns (steps, N, ...) tensors: ``q`` (root and joint coordinates), ``tau`` (PD torques) and ``foot`` (foot
    contact forces, N x 4 x 3 per step)."""
    sim = WidowGo1Sim(SimCfg(num_envs=num_envs, device=device, terrain=TerrainCfg(kind="rough"), use_cuda_graph=graph))
    if (sim._graph is not None) != graph:
        raise RuntimeError(f"expected the {'graph' if graph else 'eager'} path on {device}")
    sim._joint_q[:, ROOT_COORDS:ROOT_COORDS + sim.num_actuated] += perturbation
    g = torch.Generator(device=sim.device).manual_seed(0)
    out: dict[str, list[torch.Tensor]] = {"q": [], "tau": [], "foot": []}
    for _ in range(steps):
        sim.q_target.copy_(sim.default_q + 0.2 * torch.randn(sim.q_target.shape, generator=g, device=sim.device))
        sim.step()
        out["q"].append(sim._joint_q.clone())
        out["tau"].append(sim.torques.clone())
        out["foot"].append(sim.foot_forces.clone())
    return {k: torch.stack(v) for k, v in out.items()}


def graph_and_eager_trajectories(device: str, num_envs: int = 64, steps: int = 25) -> tuple[dict, dict]:
    """The same random-target run (:func:`random_target_run`) with the CUDA-graph and the eager physics path."""
    return random_target_run(device, True, num_envs, steps), random_target_run(device, False, num_envs, steps)


CHAOS_PERTURBATION = 1e-6
"""The start-state change [rad] of the chaos floor: far below what float reordering leaves after one step."""
FIRST_STEP_Q_ATOL = 1e-3
"""First step, every coordinate [m or rad]: the same inputs through the same kernels, only the float summation order
may differ (measured on an H100: 1.2e-7; a sim that starts a step ahead: 6.4e-3)."""
FIRST_STEP_TAU_ATOL = 0.05
"""First step, every torque [N m] (efforts up to 23.7)."""
ENSEMBLE_ATOL = {"mean_height": 5e-3, "mean_joint": 0.02, "foot_load": 0.05}
"""The rollout's ensemble statistics may differ by this much, or by :data:`FLOOR_FACTOR` times the chaos floor where
that is larger: two eager runs whose start differs by 1e-6 rad part by about 3 mm, 0.03 rad and 3 % over these 25
steps (Warp's CPU device), so a fixed bound alone fails on float reordering."""
FLOOR_FACTOR = 3.0
"""How many times the chaos floor the ensemble statistics may differ by."""


def eager_chaos_floor(device: str, num_envs: int = 64, steps: int = 25) -> dict[str, float]:
    """:func:`graph_eager_differences` of two eager runs whose start differs by :data:`CHAOS_PERTURBATION`: how far
    this contact system's ensemble statistics move on a change of float rounding's size."""
    return graph_eager_differences(random_target_run(device, False, num_envs, steps),
                                   random_target_run(device, False, num_envs, steps, CHAOS_PERTURBATION))


def graph_bounds_hold(d: dict[str, float], floor: dict[str, float]) -> bool:
    """Whether the differences ``d`` of the graph and eager runs are within the test's bounds: the first step
    element by element (:data:`FIRST_STEP_Q_ATOL`, :data:`FIRST_STEP_TAU_ATOL`), the ensemble statistics within
    :data:`ENSEMBLE_ATOL` or :data:`FLOOR_FACTOR` x the chaos floor ``floor``."""
    return (d["first_q"] <= FIRST_STEP_Q_ATOL and d["first_tau"] <= FIRST_STEP_TAU_ATOL
            and all(d[k] <= max(bound, FLOOR_FACTOR * floor[k]) for k, bound in ENSEMBLE_ATOL.items()))


def graph_eager_differences(graph: dict, eager: dict) -> dict[str, float]:
    """What the CUDA-graph test bounds: the first step element by element, then statistics over the rollout.

    Contact dynamics are chaotic, so after a few steps single elements of two float-reordered runs drift apart
    while the ensemble stays the same. Returned (all maxima of absolute differences):
    ``first_q`` / ``first_tau`` (first step, every element), ``mean_height`` (per-step mean base height over
    the worlds, m), ``mean_joint`` (per-step mean of each joint over the worlds, rad), ``foot_load`` (relative
    difference of the mean vertical foot load over the whole rollout)."""
    def height(run: dict) -> torch.Tensor:
        return run["q"][..., ROOT_POS][..., 2]

    def joints(run: dict) -> torch.Tensor:
        return run["q"][..., ROOT_COORDS:]

    d = {
        "first_q": (graph["q"][0] - eager["q"][0]).abs().max().item(),
        "first_tau": (graph["tau"][0] - eager["tau"][0]).abs().max().item(),
        "mean_height": (height(graph).mean(1) - height(eager).mean(1)).abs().max().item(),
        "mean_joint": (joints(graph).mean(1) - joints(eager).mean(1)).abs().max().item(),
    }
    load_g, load_e = graph["foot"][..., 2].abs().mean().item(), eager["foot"][..., 2].abs().mean().item()
    d["foot_load"] = abs(load_g - load_e) / max(load_e, 1e-9)
    return d


def physics_parser(description: str) -> argparse.ArgumentParser:
    """The options every physics bench takes: device, env counts, grounds, timed and warm-up policy steps."""
    parser = argparse.ArgumentParser(description=description, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--envs", type=int, nargs="+", default=[8, 32])
    parser.add_argument("--terrain", nargs="+", default=["flat", "rough"], choices=TERRAIN_KINDS)
    parser.add_argument("--steps", type=int, default=50)
    parser.add_argument("--warmup", type=int, default=10)
    return parser


def main() -> None:
    """Parse arguments, run every configuration, print a Markdown table."""
    parser = physics_parser(__doc__)
    parser.add_argument("--no-graph-compare", action="store_true", help="on CUDA, skip the eager (no graph) rows")
    parser.add_argument("--backend", nargs="+", default=["newton"], choices=("newton", "mujoco"),
                        help="simulation backends (mujoco: MuJoCo C on the CPU's cores, --device cpu only)")
    parser.add_argument("--workers", type=int, nargs="+", default=[1],
                        help="mujoco: worker processes stepping the worlds (1: in this process), one row each")
    parser.add_argument("--rollout-threads", type=int, nargs="*", default=[],
                        help="also time MuJoCo's threaded rollout of the mujoco backend's worlds with these thread "
                             "counts (physics alone, no readout: the ceiling of a CPU backend here), one row each")
    args = parser.parse_args()
    graphs = [True] if args.device == "cpu" or args.no_graph_compare else [True, False]
    if args.device == "cpu":
        graphs = [False]
    name = torch.cuda.get_device_name() if args.device.startswith("cuda") else "cpu"
    print(f"device: {args.device} ({name})")
    print("| backend | terrain | envs | CUDA graph | env-steps/s | contacts/world | build [s] | torch peak MiB | "
          "overflows |")
    print("|---|---|---|---|---|---|---|---|---|")
    runs = [(b, g, 1) for b in args.backend if b == "newton" for g in graphs]
    runs += [(b, False, k) for b in args.backend if b == "mujoco" for k in args.workers]
    for backend, graph, workers in runs:
        name = backend if backend == "newton" else f"mujoco, {workers} process{'es' if workers > 1 else ''}"
        for terrain in args.terrain:
            for n in args.envs:
                r = measure(n, args.device, terrain, graph, args.steps, args.warmup, backend, workers)
                print(f"| {name} | {terrain} | {n} | {'yes' if graph else 'no'} | {r['env_steps_per_s']:,.0f} | "
                      f"{r['contacts_per_world']:.1f} | {r['build_s']:.1f} | {r['torch_mem_mib']:.0f} | "
                      f"{r['overflows']:.0f} |", flush=True)
    for threads in args.rollout_threads:
        for terrain in args.terrain:
            for n in args.envs:
                r = measure_rollout(n, terrain, threads, args.steps, args.warmup)
                print(f"| mujoco rollout, {threads} thread{'s' if threads > 1 else ''} (physics only) | {terrain} | "
                      f"{n} | no | {r['env_steps_per_s']:,.0f} | {r['contacts_per_world']:.1f} | | | |", flush=True)


if __name__ == "__main__":
    run_main(main)
