"""Inference latency of the deployed policy (adaptation module phi + actor) per 50 Hz step, on one CPU core.

    python -m legged_manip.deploy.bench resources/policies/widow_go1 [--iterations 5000] [--torchscript FILE]

For each backend (onnxruntime with one intra-op thread, TorchScript with ``torch.set_num_threads(1)``) it times
``PolicyRuntime.step`` (s_t assembly, history update, inference, joint targets) and the bare inference call on a
batch of one, after a warm-up, with the process pinned to one core where the OS allows it, and prints a Markdown
table of mean, p50, p99 and max against the 20 ms budget. Without ``--torchscript`` the run's
``exported/policy.pt`` is used; when that is missing the TorchScript rows are left out with a line saying how to
make the file (``python -m legged_manip.export <run> --format torchscript``: exporting needs the training code, which
this package never imports).
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from legged_manip.cli import run_main
from legged_manip.deploy.layout import deploy_layouts
from legged_manip.deploy.runtime import DeployCfg, PolicyRuntime, RobotObservation
from legged_manip.robot import RobotDescription

BUDGET_MS = 20.0
"""One policy period at 50 Hz [ms]."""


def cpu_name() -> str:
    """The CPU model (from ``/proc/cpuinfo`` on Linux), else the machine type."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def pin_to_one_core() -> str:
    """Restrict this process to one CPU core where the OS supports it; returns a description."""
    if hasattr(os, "sched_setaffinity"):
        core = min(os.sched_getaffinity(0))
        os.sched_setaffinity(0, {core})
        return f"pinned to core {core}"
    return "not pinned (no sched_setaffinity on this OS)"


def sample_observation(rng: np.random.Generator, robot: RobotDescription) -> RobotObservation:
    """A plausible observation of ``robot`` near its default pose (the values do not change the cost)."""
    values = rng.normal(0.0, 0.1, deploy_layouts(robot).robot_obs.dim).astype(np.float32)
    obs = RobotObservation.from_array(values, robot)
    obs.foot_contacts = np.ones_like(obs.foot_contacts)
    return obs


def time_calls(fn: Any, iterations: int, warmup: int) -> np.ndarray:
    """Wall time of each of ``iterations`` calls of ``fn()`` after ``warmup`` untimed ones [ms]."""
    for _ in range(warmup):
        fn()
    out = np.empty(iterations)
    for i in range(iterations):
        start = time.perf_counter()
        fn()
        out[i] = time.perf_counter() - start
    return out * 1000.0


def bench_backend(path: Path, iterations: int, warmup: int, seed: int = 0) -> list[dict[str, Any]]:
    """Rows (runtime step, bare inference) of one exported file (for the robot its metadata names)."""
    runtime = PolicyRuntime.from_file(path, DeployCfg(num_threads=1))
    rng = np.random.default_rng(seed)
    observations = [sample_observation(rng, runtime.robot) for _ in range(64)]
    counter = iter(range(10**12))

    def step() -> None:
        runtime.step(observations[next(counter) % len(observations)])

    obs = runtime.policy_state(observations[0])[None, :]
    history = rng.normal(0.0, 0.1, (1, runtime.spec.history_length, runtime.layouts.policy.dim)).astype(np.float32)

    def infer() -> None:
        runtime.backend(obs, history)

    rows = []
    for what, fn in (("runtime step", step), ("inference only", infer)):
        ms = time_calls(fn, iterations, warmup)
        rows.append({"backend": runtime.backend.kind, "what": what, "mean": float(ms.mean()),
                     "p50": float(np.percentile(ms, 50)), "p99": float(np.percentile(ms, 99)),
                     "max": float(ms.max())})
    return rows


def markdown_table(rows: list[dict[str, Any]]) -> str:
    """The rows as a Markdown table, with the share of the 20 ms budget used at p99."""
    lines = ["| backend | timed | mean [ms] | p50 [ms] | p99 [ms] | max [ms] | p99 / 20 ms budget |",
             "|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['backend']} | {r['what']} | {r['mean']:.3f} | {r['p50']:.3f} | {r['p99']:.3f} | "
                     f"{r['max']:.3f} | {100 * r['p99'] / BUDGET_MS:.1f} % |")
    return "\n".join(lines)


def torchscript_file(run_dir: Path, given: Path | None) -> Path | None:
    """The TorchScript export to time: ``given``, else the run's ``exported/policy.pt``; None (and a line saying how
    to make it) when the run has none."""
    if given is not None:
        return given
    shipped = run_dir / "exported" / "policy.pt"
    if shipped.is_file():
        return shipped
    print(f"no {shipped}: timing onnxruntime only (make the TorchScript file with `python -m legged_manip.export "
          f"{run_dir} --format torchscript`)", file=sys.stderr, flush=True)
    return None


def main(argv: list[str] | None = None) -> list[dict[str, Any]]:
    """Command-line entry point; returns the table rows."""
    parser = argparse.ArgumentParser(prog="python -m legged_manip.deploy.bench", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("run_dir", type=Path, help="run directory with exported/policy.onnx")
    parser.add_argument("--onnx", type=Path, default=None, help="ONNX file (default: <run-dir>/exported/policy.onnx)")
    parser.add_argument("--torchscript", type=Path, default=None, help="TorchScript file (default: see above)")
    parser.add_argument("--iterations", type=int, default=5000, help="timed calls per row")
    parser.add_argument("--warmup", type=int, default=200, help="untimed calls before each row")
    parser.add_argument("--no-torchscript", action="store_true", help="time onnxruntime only")
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    if args.iterations < 10:
        parser.error(f"--iterations: {args.iterations} must be >= 10")
    if args.warmup < 0:
        parser.error(f"--warmup: {args.warmup} must be >= 0")
    onnx_path = args.onnx or args.run_dir / "exported" / "policy.onnx"
    if not onnx_path.is_file():
        parser.error(f"--onnx: {onnx_path} does not exist")

    paths = [onnx_path]
    script = None if args.no_torchscript else torchscript_file(args.run_dir, args.torchscript)
    if script is not None:
        paths.append(script)
    pinned = pin_to_one_core()
    if script is not None:
        import torch

        torch.set_num_threads(1)
    rows = []
    for path in paths:
        rows.extend(bench_backend(path, args.iterations, args.warmup))
    print(f"CPU: {cpu_name()}, {os.cpu_count()} logical cores, {pinned}; "
          f"{args.iterations} timed calls after {args.warmup} warm-up calls, batch 1\n")
    print(markdown_table(rows))
    return rows


if __name__ == "__main__":
    run_main(main)
