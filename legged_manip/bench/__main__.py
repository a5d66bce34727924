"""Run every benchmark and print (and optionally save) the Markdown tables.

    python -m legged_manip.bench --device cuda:0 --envs 1024 4096 8192 16384 --train-envs 4096 8192 --out bench.md

Tables: physics-only vs full env step (flat and rough), physics with and without the CUDA graph, training
samples/s with GPU memory.
"""

from __future__ import annotations

import argparse
import sys

import torch

from legged_manip.bench.env_step import bench_env, bench_training, pipeline_variants, variant_label
from legged_manip.bench.physics import graph_and_eager_trajectories, graph_eager_differences, measure
from legged_manip.cli import run_main
from legged_manip.sim.config import CONTACT_PIPELINES, TERRAIN_KINDS


def graph_gap(device: str) -> str:
    """The CUDA-graph vs eager differences the graph test bounds (64 envs, 25 random-target steps), as text."""
    d = graph_eager_differences(*graph_and_eager_trajectories(device))
    return (f"first step max |dq| {d['first_q']:.2e}, |dtau| {d['first_tau']:.2e} N m; over the rollout: mean "
            f"base height {d['mean_height'] * 1e3:.2f} mm, mean joint {d['mean_joint']:.3f} rad, "
            f"foot load {100 * d['foot_load']:.2f} %")


def main() -> None:
    """Parse arguments, run the benchmarks, print the tables."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--envs", type=int, nargs="+", default=[8, 32])
    parser.add_argument("--terrain", nargs="+", default=["flat", "rough"], choices=TERRAIN_KINDS)
    parser.add_argument("--graph-envs", type=int, nargs="*", default=None,
                        help="env counts for the graph vs eager comparison (CUDA only; default: the second --envs)")
    parser.add_argument("--train-envs", type=int, nargs="*", default=[16])
    parser.add_argument("--train-iterations", type=int, default=3)
    parser.add_argument("--steps", type=int, default=50)
    parser.add_argument("--backend", nargs="+", default=["newton"], choices=("newton", "mujoco"),
                        help="simulation backends of the env and training tables (mujoco: --device cpu only)")
    parser.add_argument("--contact-pipeline", nargs="+", default=None, choices=CONTACT_PIPELINES,
                        help="who finds the newton backend's contacts, one row each (default: the task's)")
    parser.add_argument("--out", default="")
    parser.add_argument("--check-graph", action="store_true",
                        help="first compare 25 steps of the graph and eager physics paths (CUDA) and print the gap")
    args = parser.parse_args()
    lines: list[str] = []

    def emit(line: str = "") -> None:
        print(line, flush=True)
        lines.append(line)

    name = torch.cuda.get_device_name() if args.device.startswith("cuda") else "cpu"
    if args.check_graph and args.device.startswith("cuda"):
        emit(f"graph vs eager physics, 64 envs x 25 steps: {graph_gap(args.device)}")
    emit(f"device: `{args.device}` ({name}); command: `python -m legged_manip.bench {' '.join(sys.argv[1:])}`")
    emit()
    emit("| backend | terrain | envs | physics env-steps/s | full env-steps/s | full / physics time | "
         "MiB per env (torch) |")
    emit("|---|---|---|---|---|---|---|")
    variants = pipeline_variants(args.backend, args.contact_pipeline)
    for backend, pipeline in variants:
        for terrain in args.terrain:
            for n in args.envs:
                r = bench_env(n, args.device, terrain, args.steps, warmup=5, backend=backend, pipeline=pipeline)
                emit(f"| {variant_label(backend, pipeline)} | {terrain} | {n} | {r['physics']:,.0f} | "
                     f"{r['full']:,.0f} | {r['ratio']:.2f} | {r['mem_mib'] / n:.3f} |")
    if args.device.startswith("cuda"):
        graph_envs = args.graph_envs if args.graph_envs is not None else args.envs[1:2]
        emit()
        emit("| terrain | envs | CUDA graph | physics env-steps/s | contacts/world | overflow steps |")
        emit("|---|---|---|---|---|---|")
        for n in graph_envs:
            for graph in (True, False):
                r = measure(n, args.device, "rough", graph, args.steps, warmup=5)
                emit(f"| rough | {n} | {'yes' if graph else 'no'} | {r['env_steps_per_s']:,.0f} | "
                     f"{r['contacts_per_world']:.1f} | {r['overflows']:.0f} |")
    if args.train_envs:
        emit()
        emit("| backend | envs | training samples/s (rollout + PPO, 40 steps/env) | torch peak MiB |")
        emit("|---|---|---|---|")
        for backend, pipeline in variants:
            for n in args.train_envs:
                r = bench_training(n, args.device, args.train_iterations, backend, pipeline)
                emit(f"| {variant_label(backend, pipeline)} | {n} | {r['samples_per_s']:,.0f} | {r['mem_mib']:.0f} |")
    if args.out:
        with open(args.out, "w") as f:
            f.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    run_main(main)
