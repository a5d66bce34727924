"""Full environment-step throughput versus physics only, and end-to-end training throughput.

Usage::

    python -m legged_manip.bench.env_step --device cuda:0 --envs 1024 4096 8192 16384
    python -m legged_manip.bench.env_step --device cuda:0 --envs 4096 8192 --train-iterations 5

For each env count it prints physics-only env-steps/s (the simulation core stepping with fixed targets), full
env-steps/s (physics, PD, commands, observations with history, rewards, terminations, resets), their time ratio,
and, with ``--train-iterations``, training samples/s of the whole rsl-rl loop (rollout + PPO update) and the
peak GPU memory per env.
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from typing import Any

import torch

from legged_manip.bench.physics import sync
from legged_manip.cli import run_main
from legged_manip.sim.config import TERRAIN_KINDS, SimCfg, TerrainCfg
from legged_manip.tasks.registry import get_task, make_env


def pipeline_variants(backends: list[str], pipelines: list[str] | None) -> list[tuple[str, str | None]]:
    """(backend, contact pipeline) of every row of a bench table: each of ``pipelines`` for ``newton``, the
    default (None) where none is given; MuJoCo C has its own detection only."""
    return [(b, p) for b in backends for p in (pipelines or [None] if b == "newton" else [None])]


def variant_label(backend: str, pipeline: str | None) -> str:
    """A row's backend column: ``newton (newton contacts)`` where a pipeline is named."""
    return backend if pipeline is None else f"{backend} ({pipeline} contacts)"


def _sim_cfg(sim: SimCfg, pipeline: str | None, **changes: Any) -> SimCfg:
    """``sim`` with ``changes`` and, unless ``pipeline`` is None, that contact pipeline."""
    contact = sim.contact if pipeline is None else dataclasses.replace(sim.contact, pipeline=pipeline)
    return dataclasses.replace(sim, contact=contact, **changes)


def bench_env(num_envs: int, device: str, terrain: str, steps: int, warmup: int,
              backend: str = "newton", pipeline: str | None = None) -> dict[str, float]:
    """Time the simulation core alone and the full env step on the same env (``backend``: ``newton`` or
    ``mujoco``, ``--env.sim.backend``; ``pipeline``: who finds Newton's contacts, ``--env.sim.contact.pipeline``,
    None: the task's); returns the figures."""
    cfg = get_task("widow_go1").env_cfg_factory(num_envs=num_envs, device=device)
    cfg = dataclasses.replace(cfg, sim=_sim_cfg(cfg.sim, pipeline, terrain=TerrainCfg(kind=terrain), backend=backend))
    if device.startswith("cuda"):
        torch.cuda.reset_peak_memory_stats()
    env = make_env(cfg)
    g = torch.Generator(device=env.device).manual_seed(0)
    actions = 0.3 * torch.randn(num_envs, env.num_actions, generator=g, device=env.device)
    for _ in range(warmup):
        env.step(actions)
        env.sim.step()
    sync(device)
    t0 = time.perf_counter()
    for _ in range(steps):
        env.sim.step()
    sync(device)
    physics = time.perf_counter() - t0
    t0 = time.perf_counter()
    for _ in range(steps):
        env.step(actions)
    sync(device)
    full = time.perf_counter() - t0
    mem = torch.cuda.max_memory_allocated() / 2**20 if device.startswith("cuda") else float("nan")
    return {"physics": num_envs * steps / physics, "full": num_envs * steps / full, "ratio": full / physics,
            "mem_mib": mem}


def bench_training(num_envs: int, device: str, iterations: int, backend: str = "newton",
                   pipeline: str | None = None) -> dict[str, float]:
    """Samples/s of the rsl-rl loop (40 steps per env, 5 epochs x 4 mini-batches), after one warm-up iteration, on
    the simulation ``backend`` (``pipeline``: who finds Newton's contacts; None: the task's)."""
    from rsl_rl_ext.runner import ROAOnPolicyRunner

    spec = get_task("widow_go1")
    cfg = spec.env_cfg_factory(num_envs=num_envs, device=device)
    env = make_env(dataclasses.replace(cfg, sim=_sim_cfg(cfg.sim, pipeline, backend=backend)))
    agent = dataclasses.replace(spec.agent_cfg_factory(), num_steps_per_env=40, save_interval=10_000_000)
    runner = ROAOnPolicyRunner(env, agent.to_rsl_rl_dict(), log_dir=None, device=device)
    runner.learn(num_learning_iterations=1)
    sync(device)
    t0 = time.perf_counter()
    runner.learn(num_learning_iterations=iterations)
    sync(device)
    dt = time.perf_counter() - t0
    mem = torch.cuda.max_memory_allocated() / 2**20 if device.startswith("cuda") else float("nan")
    return {"samples_per_s": num_envs * 40 * iterations / dt, "mem_mib": mem}


def main() -> None:
    """Parse arguments and print the tables."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--envs", type=int, nargs="+", default=[16])
    parser.add_argument("--terrain", default="rough", choices=TERRAIN_KINDS)
    parser.add_argument("--steps", type=int, default=50)
    parser.add_argument("--warmup", type=int, default=5)
    parser.add_argument("--train-iterations", type=int, default=0)
    parser.add_argument("--train-envs", type=int, nargs="+", default=None)
    args = parser.parse_args()
    name = torch.cuda.get_device_name() if args.device.startswith("cuda") else "cpu"
    print(f"device: {args.device} ({name}), terrain: {args.terrain}")
    print("| envs | physics env-steps/s | full env-steps/s | full / physics time | torch peak MiB | MiB per env |")
    print("|---|---|---|---|---|---|")
    for n in args.envs:
        r = bench_env(n, args.device, args.terrain, args.steps, args.warmup)
        print(f"| {n} | {r['physics']:,.0f} | {r['full']:,.0f} | {r['ratio']:.2f} | {r['mem_mib']:.0f} | "
              f"{r['mem_mib'] / n:.3f} |", flush=True)
    if args.train_iterations:
        print("\n| envs | training samples/s | torch peak MiB |")
        print("|---|---|---|")
        for n in args.train_envs or args.envs:
            r = bench_training(n, args.device, args.train_iterations)
            print(f"| {n} | {r['samples_per_s']:,.0f} | {r['mem_mib']:.0f} |", flush=True)


if __name__ == "__main__":
    run_main(main)
