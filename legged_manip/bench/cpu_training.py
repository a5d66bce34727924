"""Training throughput of the ``cpu-mujoco`` preset against the physics ceiling of the same worlds, quiet and with
one core kept busy.

    python -m legged_manip.bench.cpu_training [--iterations 8] [--skip 2] [--ceiling-steps 40]
                                              [--ceiling-warmup 50] [--no-busy] [--torch-threads N]

Prints one table: training samples/s of the preset (its envs, steps per env, flat ground, the default worker and
thread settings; the mean of the iterations after the first ``--skip``), the physics ceiling (MuJoCo's own
threaded rollout of the same number of worlds on as many threads as there are cores,
:func:`legged_manip.bench.physics.measure_rollout`, timed after ``--ceiling-warmup`` policy steps, when the robots,
which spawn in the air, stand; its contacts a world are printed), their ratio, and the training figure again with a
helper process spinning on one core (as another job or an evaluation beside a run would), against the quiet one. Each
training run is a fresh ``python -m legged_manip.train`` process in a temporary folder.
"""

from __future__ import annotations

import argparse
import csv
import os
import subprocess
import sys
import tempfile
from pathlib import Path

from legged_manip.cli import run_main

SPIN = "while True:\n    pass\n"
"""The helper that keeps one core busy."""


def training_samples_per_s(iterations: int, skip: int, extra: tuple[str, ...] = ()) -> float:
    """Mean ``samples_per_s`` of iterations ``skip`` .. ``iterations - 1`` of a fresh ``cpu-mujoco`` run."""
    with tempfile.TemporaryDirectory() as tmp:
        run = Path(tmp) / "run"
        cmd = [sys.executable, "-m", "legged_manip.train", "widow_go1", "--preset", "cpu-mujoco", "--run-dir",
               str(run), "--agent.max-iterations", str(iterations), "--no-plot", *extra]
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        with open(run / "metrics.csv") as f:
            rates = [float(r["samples_per_s"]) for r in csv.DictReader(f)][skip:]
    if not rates:
        raise ValueError(f"--iterations {iterations} leaves no iteration after --skip {skip}")
    return sum(rates) / len(rates)


def preset_size() -> tuple[int, int]:
    """(envs, steps per env) of the ``cpu-mujoco`` preset."""
    from legged_manip.tasks.presets import preset_cfgs

    env, agent = preset_cfgs("widow_go1", "cpu-mujoco")
    return env.sim.num_envs, agent.num_steps_per_env


def main(argv: list[str] | None = None) -> dict[str, float]:
    """Parse arguments, measure, print the table; returns the figures."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--iterations", type=int, default=8, help="training iterations of each run")
    parser.add_argument("--skip", type=int, default=2, help="first iterations left out of the mean (start-up)")
    parser.add_argument("--ceiling-steps", type=int, default=40, help="policy steps of the rollout ceiling")
    parser.add_argument("--ceiling-warmup", type=int, default=50,
                        help="policy steps before the ceiling is timed (50 = 1 s: the robots have landed)")
    parser.add_argument("--no-busy", action="store_true", help="skip the run beside a busy core")
    parser.add_argument("--torch-threads", type=int, default=0,
                        help="train's --torch-threads (0: its automatic choice; the number of cores: torch's default)")
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    if args.iterations <= args.skip or args.skip < 0:
        parser.error(f"--iterations {args.iterations} must exceed --skip {args.skip} (>= 0)")
    if args.ceiling_steps < 1:
        parser.error(f"--ceiling-steps: {args.ceiling_steps} must be >= 1")
    from legged_manip.bench.physics import measure_rollout

    if args.torch_threads < 0:
        parser.error(f"--torch-threads: {args.torch_threads} must be >= 0")
    if args.ceiling_warmup < 0:
        parser.error(f"--ceiling-warmup: {args.ceiling_warmup} must be >= 0")
    envs, steps = preset_size()
    cores = len(os.sched_getaffinity(0))
    extra = ("--torch-threads", str(args.torch_threads))
    out = {"training": training_samples_per_s(args.iterations, args.skip, extra)}
    ceiling = measure_rollout(envs, "flat", cores, steps=args.ceiling_steps, warmup=args.ceiling_warmup)
    out["ceiling"], out["ceiling_contacts"] = ceiling["env_steps_per_s"], ceiling["contacts_per_world"]
    if not args.no_busy:
        spinner = subprocess.Popen([sys.executable, "-c", SPIN])
        try:
            out["training_busy"] = training_samples_per_s(args.iterations, args.skip, extra)
        finally:
            spinner.kill()
            spinner.wait()
    print(f"cpu-mujoco preset: {envs} envs x {steps} steps, flat ground; {cores} cores; iterations {args.skip}-"
          f"{args.iterations - 1} of each run; --torch-threads {args.torch_threads}\n")
    print("| figure | samples/s | ratio |\n|---|---|---|")
    print(f"| training, quiet | {out['training']:,.0f} | {out['training'] / out['ceiling']:.2f} of the ceiling |")
    print(f"| physics ceiling (MuJoCo's threaded rollout, {cores} threads, after {args.ceiling_warmup} steps; "
          f"{out['ceiling_contacts']:.1f} contacts a world) | {out['ceiling']:,.0f} | 1.00 |")
    if "training_busy" in out:
        print(f"| training, one core kept busy | {out['training_busy']:,.0f} | "
              f"{out['training_busy'] / out['training']:.2f} of quiet |")
    return out


if __name__ == "__main__":
    run_main(main)
