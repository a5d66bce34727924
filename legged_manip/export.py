"""Export a run's checkpoint as a deployable policy (adaptation module phi + actor) with its metadata.

    python -m legged_manip.export <run-dir> [--checkpoint N] [--format onnx torchscript] [--out DIR]

Writes ``<out>/policy.onnx`` and/or ``<out>/policy.pt``; the default ``<out>`` is ``<run-dir>/exported`` for a run of
one's own and ``logs/evaluations/<its path>/exported`` for a folder of the checkout such as the shipped policy, whose
committed export is not rewritten (``legged_manip.runs.outputs_dir``; ``--out`` wins). The env is built on the
CPU with one world only to size the networks; nothing is simulated. rsl-rl's printout of the networks is shown
with ``--verbose`` only.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

from confcheck import ConfigError
from legged_manip.cli import run_main


def export_run(run_dir: Path, checkpoint: int | None = None, formats: tuple[str, ...] = ("onnx",),
               out: Path | None = None, verbose: bool = False) -> list[Path]:
    """Export ``run_dir``'s newest checkpoint (or ``model_<checkpoint>.pt``); returns the written files.

    ``verbose`` prints rsl-rl's printout of the networks when the runner is built."""
    from legged_manip.policies import make_runner
    from legged_manip.runs import checkpoint_path, load_run_args, outputs_dir
    from legged_manip.tasks.registry import make_env
    from rsl_rl_ext.export import PolicyMetadata, export_onnx, export_torchscript

    args = load_run_args(run_dir)
    ckpt = checkpoint_path(run_dir, checkpoint)
    sim = dataclasses.replace(args.env.sim, num_envs=1, device="cpu")
    env = make_env(dataclasses.replace(args.env, sim=sim), task=args.task)
    runner = make_runner(env, args.agent.to_rsl_rl_dict(), "cpu", verbose=verbose)
    runner.load(str(ckpt), map_location="cpu")
    robot = env.robot
    blocks = env.obs_layouts.policy.blocks + env.actor_extra_blocks  # the groups the actor reads after s_t
    meta = PolicyMetadata(
        joint_names=robot.actuated_joints, default_joint_pos=robot.default_actuated_pos,
        action_delta_range=env.cfg.control.action_scale, dt=env.dt, observation_layout=blocks,
        extra={"task": args.task, "robot": robot.name, "checkpoint": ckpt.name,
               "history_length": env.cfg.history_length},
    )
    out = outputs_dir(run_dir) / "exported" if out is None else out
    written = []
    for fmt in formats:
        if fmt == "onnx":
            written.append(Path(export_onnx(runner.alg.get_policy(), out / "policy.onnx", meta)))
        elif fmt == "torchscript":
            written.append(Path(export_torchscript(runner.alg.get_policy(), out / "policy.pt", meta)))
        else:
            raise ConfigError(f"format: {fmt!r} is not one of ['onnx', 'torchscript']")
    return written


def main(argv: list[str] | None = None) -> list[Path]:
    """Command-line entry point."""
    parser = argparse.ArgumentParser(prog="python -m legged_manip.export", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("run_dir", type=Path)
    parser.add_argument("--checkpoint", type=int, default=None, help="iteration; default: the newest")
    parser.add_argument("--format", nargs="+", default=["onnx"], choices=("onnx", "torchscript"))
    parser.add_argument("--out", type=Path, default=None, help="output folder; default: <run-dir>/exported "
                        "(logs/evaluations/<path>/exported for a folder of the checkout)")
    parser.add_argument("--verbose", action="store_true", help="print rsl-rl's printout of the networks")
    args = parser.parse_args(argv)
    try:
        written = export_run(args.run_dir, args.checkpoint, tuple(args.format), args.out, verbose=args.verbose)
    except (ConfigError, FileNotFoundError) as err:
        raise SystemExit(f"error: {err}") from None
    for path in written:
        print(f"wrote {path}")
    return written


if __name__ == "__main__":
    run_main(main, sys.argv[1:])
