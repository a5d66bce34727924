"""Seeds x variants of a training run, and their aggregate curves (the paper's Figure 2) and final-value table.

    python -m legged_manip.sweep <sweep.yaml> [--logs-dir DIR] [--dry-run] [--no-aggregate]
    python -m legged_manip.sweep aggregate <sweep-dir> [--spread minmax|std] [--smooth N] [--publish DIR]
    python -m legged_manip.sweep evaluate <sweep-dir> [--worlds K] [--seconds S] [--device cuda:0]

A sweep file (YAML)::

    name: advantage_mixing                # the sweep directory's name (default: the file's stem)
    task: widow_go1                       # a registered task
    base: ["--preset", "paper"]           # train overrides shared by every run
    variants:                             # variant name -> its train overrides
      mixing: ["--agent.algorithm.mixing"]
      no_mixing: ["--agent.algorithm.no-mixing"]
    seeds: [1, 2, 3]                      # each passed as --agent.seed S
    devices: ["cuda:0", "cuda:1"]         # optional: one concurrent run per device
    logs_dir: logs                        # optional: root of logs/sweeps/ (default: the repository's logs/)

Every run is an ordinary run directory ``<logs_dir>/sweeps/<name>/<variant>_seed<S>/`` (``python -m
legged_manip.play`` works on it). Without ``devices`` or with one device the runs train one after the other in this
process; with several devices each run is a ``python -m legged_manip.train`` subprocess, one per device at a time,
its console output in ``<variant>_seed<S>.log``. A finished run gets a ``done`` marker and is skipped when the sweep
is run again; an unfinished one with a checkpoint is resumed, one without a checkpoint is started again. The
aggregate step (curves and table, :mod:`legged_manip.sweep_report`) runs at the end.
"""

from __future__ import annotations

import argparse
import datetime
import gc
import json
import os
import queue
import re
import shutil
import subprocess
import sys
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from confcheck import ConfigError
from legged_manip import LOGS_DIR
from legged_manip.cli import RunFailed, run_main
from legged_manip.runs import has_checkpoint, is_run_dir, last_iteration, portable_argv, portable_path
from legged_manip.sweep_report import DONE_FILE, RUN_DIR_RE, SWEEP_COPY, SweepError, aggregate, find_runs, publish

NAME_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")
"""Allowed sweep and variant names (they become directory names)."""
SWEEP_KEYS = ("name", "task", "base", "variants", "seeds", "devices", "logs_dir")
"""Keys a sweep file may hold."""
RESERVED_FLAGS = ("--agent.seed", "--run-dir", "--logs-dir", "--run-name", "--resume")
"""Train flags the sweep sets itself; they may not appear in ``base`` or a variant."""


@dataclass(kw_only=True)
class SweepCfg:
    """A parsed and checked sweep file."""

    name: str
    """Name of the sweep directory under ``<logs_dir>/sweeps/``."""
    task: str
    """Registered task of every run."""
    base: list[str] = field(default_factory=list)
    """Train overrides shared by every run."""
    variants: dict[str, list[str]] = field(default_factory=dict)
    """Variant name to its train overrides (in file order)."""
    seeds: list[int] = field(default_factory=list)
    """Seeds, each run as ``--agent.seed S``."""
    devices: list[str] = field(default_factory=list)
    """Devices for concurrent runs (empty: the device the overrides give, one run at a time)."""
    logs_dir: str = str(LOGS_DIR)
    """Root of ``sweeps/<name>/``."""

    @property
    def sweep_dir(self) -> Path:
        """``<logs_dir>/sweeps/<name>``."""
        return Path(self.logs_dir) / "sweeps" / self.name

    def runs(self) -> list[Run]:
        """Every (variant, seed) run, seeds outermost: on one device the variants of seed 1 train first, so an
        interrupted sweep already holds a paired comparison."""
        return [Run(variant=v, seed=s, overrides=o, cfg=self) for s in self.seeds for v, o in self.variants.items()]


@dataclass(kw_only=True)
class Run:
    """One run of a sweep."""

    variant: str
    """Variant name."""
    seed: int
    """Seed."""
    overrides: list[str]
    """The variant's train overrides."""
    cfg: SweepCfg
    """The sweep it belongs to."""

    @property
    def name(self) -> str:
        """``<variant>_seed<S>``."""
        return f"{self.variant}_seed{self.seed}"

    @property
    def run_dir(self) -> Path:
        """The run's directory."""
        return self.cfg.sweep_dir / self.name

    def train_argv(self, device: str | None = None) -> list[str]:
        """The train command line of a fresh start (without ``--run-dir``)."""
        argv = [self.cfg.task, *self.cfg.base, *self.overrides, "--agent.seed", str(self.seed)]
        return argv + (["--device", device] if device else [])


def _str_list(value: Any, where: str) -> list[str]:
    """A list of CLI tokens; YAML numbers and booleans become their text."""
    if value is None:
        return []
    if not isinstance(value, list):
        raise SweepError(f"{where}: expected a list of command-line tokens, got {type(value).__name__} {value!r}")
    out = []
    for tok in value:
        if isinstance(tok, bool):
            out.append("True" if tok else "False")
        elif isinstance(tok, int | float | str):
            out.append(str(tok))
        else:
            raise SweepError(f"{where}: {tok!r} is not a command-line token (a string or a number)")
    for tok in out:
        flag = tok.split("=", 1)[0]
        if flag in RESERVED_FLAGS:
            raise SweepError(f"{where}: {flag} is set by the sweep itself; remove it")
    return out


def load_sweep(path: Path, logs_dir: str | None = None) -> SweepCfg:
    """Read and check a sweep file; ``logs_dir`` overrides the file's ``logs_dir``."""
    from legged_manip.tasks.registry import task_names

    if not path.is_file():
        raise SweepError(f"sweep file {path} does not exist")
    try:
        raw = yaml.safe_load(path.read_text())
    except yaml.YAMLError as err:
        raise SweepError(f"{path}: not valid YAML ({err})") from None
    if not isinstance(raw, dict):
        raise SweepError(f"{path}: expected a mapping with the keys {list(SWEEP_KEYS)}")
    unknown = sorted(set(raw) - set(SWEEP_KEYS))
    if unknown:
        raise SweepError(f"{path}: unknown keys {unknown}; allowed: {list(SWEEP_KEYS)}")
    name = str(raw.get("name") or path.stem)
    if not NAME_RE.match(name):
        raise SweepError(f"{path}: name: {name!r} must be letters, digits, '_', '.', '-'")
    task = raw.get("task")
    if task not in task_names():
        raise SweepError(f"{path}: task: {task!r} is not registered; registered tasks: {', '.join(task_names())}")
    variants_raw = raw.get("variants")
    if not isinstance(variants_raw, dict) or not variants_raw:
        raise SweepError(f"{path}: variants: expected a non-empty mapping of variant name -> list of overrides")
    variants: dict[str, list[str]] = {}
    for vname, overrides in variants_raw.items():
        vname = str(vname)
        if not NAME_RE.match(vname) or RUN_DIR_RE.match(vname):
            raise SweepError(f"{path}: variants: {vname!r} must be letters, digits, '_', '.', '-' (no '_seed<N>')")
        variants[vname] = _str_list(overrides, f"{path}: variants.{vname}")
    seeds = raw.get("seeds", [1])
    if (not isinstance(seeds, list) or not seeds
            or not all(isinstance(s, int) and not isinstance(s, bool) and s >= 0 for s in seeds)):
        raise SweepError(f"{path}: seeds: expected a non-empty list of integers >= 0, got {seeds!r}")
    if len(set(seeds)) != len(seeds):
        raise SweepError(f"{path}: seeds: {seeds!r} repeats a seed")
    devices = _str_list(raw.get("devices"), f"{path}: devices")
    base = _str_list(raw.get("base"), f"{path}: base")
    tokens = [*base, *(t for overrides in variants.values() for t in overrides)]
    if devices and any(t.split("=", 1)[0] == "--device" for t in tokens):
        raise SweepError(f"{path}: --device is given by 'devices'; remove it from base and the variants")
    root = logs_dir if logs_dir is not None else raw.get("logs_dir", str(LOGS_DIR))
    return SweepCfg(name=name, task=task, base=base, variants=variants, seeds=list(seeds), devices=devices,
                    logs_dir=str(root))


def check_runs(cfg: SweepCfg, dry_run: bool = False) -> dict[str, int]:
    """Parse every run's train command line (nothing is built); returns each run's ``max_iterations``.

    A device this machine lacks is an error, or a printed warning with ``dry_run`` (a GPU sweep planned elsewhere).
    """
    from legged_manip.cli import check_device
    from legged_manip.train import parse_args

    iterations = {}
    devices: set[str] = set(cfg.devices)
    for run in cfg.runs():
        argv = run.train_argv(cfg.devices[0] if cfg.devices else None)
        try:
            args = parse_args(argv, devices=False)
        except SystemExit as err:
            detail = f": {err.code}" if isinstance(err.code, str) else " (see the message above)"
            raise SweepError(f"run {run.name}: the train overrides {argv[1:]} do not parse{detail}") from None
        except ConfigError as err:
            raise SweepError(f"run {run.name}: {err}") from None
        assert not isinstance(args, tuple)
        iterations[run.name] = args.agent.max_iterations
        devices.add(args.device)
    for device in sorted(devices):
        try:
            check_device(device)
        except ConfigError as err:
            if not dry_run:
                raise SweepError(str(err)) from None
            print(f"[sweep] warning: {err}", flush=True)
    return iterations


def is_finished(run_dir: Path, max_iterations: int) -> bool:
    """Whether the run has a ``done`` marker, or a ``metrics.csv`` reaching ``max_iterations`` and a checkpoint."""
    if (run_dir / DONE_FILE).is_file():
        return True
    last = last_iteration(run_dir)
    return last is not None and last >= max_iterations - 1 and has_checkpoint(run_dir)


def write_done(run_dir: Path, argv: Sequence[str], max_iterations: int, seconds: float) -> None:
    """Write the ``done`` marker (JSON: the command line, its paths in the repository relative to it, the iterations,
    when, how long)."""
    info = {"argv": portable_argv(list(argv)), "max_iterations": max_iterations,
            "last_iteration": last_iteration(run_dir),
            "finished": datetime.datetime.now().isoformat(timespec="seconds"), "seconds": round(seconds, 1)}
    (run_dir / DONE_FILE).write_text(json.dumps(info, indent=2) + "\n")


def shown(token: str | Path) -> str:
    """How the console shows a path or command-line token: an absolute path inside the working directory relative to
    it (what the user can paste back from where they ran the sweep), anything else as given."""
    text = str(token)
    if not Path(text).is_absolute():
        return text
    path, cwd = Path(text), Path.cwd()
    return path.relative_to(cwd).as_posix() if path.is_relative_to(cwd) and path != cwd else text


def _prepare(run: Run, max_iterations: int, dry_run: bool = False) -> list[str] | None:
    """The train command line that (re)starts ``run``; None when it is finished (``dry_run``: change nothing)."""
    run_dir = run.run_dir
    if is_finished(run_dir, max_iterations):
        if not (run_dir / DONE_FILE).is_file() and not dry_run:
            write_done(run_dir, run.train_argv(), max_iterations, 0.0)
        return None
    if is_run_dir(run_dir) and has_checkpoint(run_dir):
        return ["--resume", str(run_dir)]
    if run_dir.exists():
        print(f"[sweep] {run.name}: unfinished without a checkpoint; starting it again", flush=True)
        if not dry_run:
            shutil.rmtree(run_dir)
    return ["--run-dir", str(run_dir)]


def _run_in_process(run: Run, argv: list[str]) -> None:
    """Train one run in this process."""
    from legged_manip import train

    train.main(argv)
    gc.collect()
    try:
        import torch

        if torch.cuda.is_available():
            torch.cuda.empty_cache()
    except ImportError:  # pragma: no cover
        pass


INTERRUPTED_EXIT_CODES = (130, 143)
"""Exit statuses of a training run stopped by Ctrl-C (SIGINT) or SIGTERM after saving its checkpoint."""


def _run_subprocess(run: Run, argv: list[str]) -> None:
    """Train one run as a ``python -m legged_manip.train`` subprocess, its output in ``<run>.log``."""
    log = run.cfg.sweep_dir / f"{run.name}.log"
    with open(log, "a") as f:
        f.write(f"$ python -m legged_manip.train {' '.join(portable_argv(argv))}\n")
        f.flush()
        env = {**os.environ, "PYTHONUNBUFFERED": "1"}
        proc = subprocess.run([sys.executable, "-m", "legged_manip.train", *argv], stdout=f,
                              stderr=subprocess.STDOUT, env=env, check=False)
    if proc.returncode in INTERRUPTED_EXIT_CODES:
        raise SystemExit(proc.returncode)
    if proc.returncode != 0:
        raise RuntimeError(f"exit status {proc.returncode}; see {log}")


def run_sweep(cfg: SweepCfg, dry_run: bool = False) -> dict[str, str]:
    """Train every unfinished run of ``cfg``; returns each run's outcome (``done``, ``skipped``, ``failed: ...``)."""
    max_its = check_runs(cfg, dry_run)
    if not dry_run:
        cfg.sweep_dir.mkdir(parents=True, exist_ok=True)
        copy = {"name": cfg.name, "task": cfg.task, "base": cfg.base, "variants": cfg.variants, "seeds": cfg.seeds,
                "devices": cfg.devices, "logs_dir": portable_path(cfg.logs_dir)}
        (cfg.sweep_dir / SWEEP_COPY).write_text(yaml.safe_dump(copy, sort_keys=False))
    parallel = len(cfg.devices) > 1
    todo: queue.Queue[tuple[Run, list[str]]] = queue.Queue()
    outcome: dict[str, str] = {}
    for run in cfg.runs():
        prep = _prepare(run, max_its[run.name], dry_run)
        if prep is None:
            outcome[run.name] = "skipped"
            print(f"[sweep] {run.name}: finished before; skipped", flush=True)
        else:
            todo.put((run, prep))
    total = todo.qsize()
    print(f"[sweep] {shown(cfg.sweep_dir)}: {total} of {len(outcome) + total} runs to train"
          + (f" on {len(cfg.devices)} devices" if parallel else ""), flush=True)
    lock = threading.Lock()

    stopping = threading.Event()  # a run was interrupted: no further run starts

    def work(device: str | None) -> None:
        while not stopping.is_set():
            try:
                run, prep = todo.get_nowait()
            except queue.Empty:
                return
            argv = prep if prep[0] == "--resume" else [*run.train_argv(device), *prep]
            with lock:
                print(f"[sweep] {run.name}: python -m legged_manip.train {' '.join(map(shown, argv))}", flush=True)
            if dry_run:
                outcome[run.name] = "dry run"
                continue
            t0 = time.perf_counter()
            try:
                (_run_subprocess if parallel else _run_in_process)(run, argv)
            except KeyboardInterrupt:
                raise
            except SystemExit as err:
                if err.code in INTERRUPTED_EXIT_CODES:  # Ctrl-C or SIGTERM: train saved a checkpoint; stop here
                    outcome[run.name] = "interrupted"
                    with lock:
                        print(f"[sweep] {run.name}: interrupted (exit status {err.code}); its checkpoint is saved, "
                              "run the sweep again to resume it", flush=True)
                    stopping.set()
                    return
                outcome[run.name] = f"failed: {err}"
                with lock:
                    print(f"[sweep] {run.name}: failed: {err}", flush=True)
                continue
            except Exception as err:  # one failed run does not stop the others
                outcome[run.name] = f"failed: {err}"
                with lock:
                    print(f"[sweep] {run.name}: failed: {err}", flush=True)
                continue
            last = last_iteration(run.run_dir)
            if last is not None and last >= max_its[run.name] - 1:
                write_done(run.run_dir, argv, max_its[run.name], time.perf_counter() - t0)
                outcome[run.name] = "done"
            else:
                outcome[run.name] = f"failed: stopped at iteration {last} of {max_its[run.name]}"
                if not parallel:  # an interrupted in-process run (Ctrl-C is caught by train) stops the sweep
                    raise RunFailed(f"[sweep] {run.name} stopped early; run the sweep again to resume it")

    if parallel:
        threads = [threading.Thread(target=work, args=(d,), daemon=True) for d in cfg.devices]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
    else:
        work(cfg.devices[0] if cfg.devices else None)
    if stopping.is_set():
        raise KeyboardInterrupt
    return outcome


def evaluate_sweep(sweep_dir: Path, worlds: int, seconds: float | None, seed: int, device: str) -> dict[str, Any]:
    """``python -m legged_manip.evaluate latents`` over every run of ``sweep_dir`` (newest checkpoints), written to
    ``<sweep-dir>/latents/`` (:data:`legged_manip.sweep_report.LATENTS_DIR`), which :func:`aggregate` reads."""
    from legged_manip.evaluate.__main__ import main as evaluate_main
    from legged_manip.sweep_report import LATENTS_DIR

    run_dirs = [str(d) for seeds in find_runs(sweep_dir).values() for d in seeds.values()]
    if not run_dirs:
        raise SweepError(f"{sweep_dir} holds no run directories <variant>_seed<S>/ with a metrics.csv")
    argv = ["latents", *run_dirs, "--worlds", str(worlds), "--seed", str(seed), "--device", device,
            "--out", str(sweep_dir / LATENTS_DIR)]
    return evaluate_main(argv + ([] if seconds is None else ["--seconds", str(seconds)]))


def main(argv: list[str] | None = None) -> dict[str, Any]:
    """Command-line entry point: run a sweep file (then aggregate), ``aggregate`` or ``evaluate`` a sweep
    directory."""
    argv = sys.argv[1:] if argv is None else argv
    try:
        if argv[:1] == ["evaluate"]:
            p = argparse.ArgumentParser(prog="python -m legged_manip.sweep evaluate",
                                        description="Every run of a sweep in deployment mode (phi) and with mu "
                                                    "(python -m legged_manip.evaluate latents) into "
                                                    "<sweep-dir>/latents/; aggregate's summary then shows it.")
            p.add_argument("sweep_dir", help="logs/sweeps/<name>")
            p.add_argument("--worlds", type=int, default=64, help="worlds, one episode each per run and latent")
            p.add_argument("--seconds", type=float, default=None, help="episode length [s] (default: the runs')")
            p.add_argument("--seed", type=int, default=0, help="seed of the evaluation envs")
            p.add_argument("--device", default="cpu", help="cpu or cuda:<k>")
            ns = p.parse_args(argv[1:])
            return evaluate_sweep(Path(ns.sweep_dir), ns.worlds, ns.seconds, ns.seed, ns.device)
        if argv[:1] == ["aggregate"]:
            p = argparse.ArgumentParser(prog="python -m legged_manip.sweep aggregate",
                                        description="Curves and final-value table of a sweep directory.")
            p.add_argument("sweep_dir", help="logs/sweeps/<name>")
            p.add_argument("--spread", choices=("minmax", "std"), default="minmax", help="shaded band across seeds")
            p.add_argument("--smooth", type=int, default=1, help="moving mean over this many iterations")
            p.add_argument("--publish", default="", metavar="DIR",
                           help="then copy the report and each run's metrics and configs (no checkpoints) into DIR, "
                                "e.g. resources/results/<sweep>")
            ns = p.parse_args(argv[1:])
            result = aggregate(Path(ns.sweep_dir), ns.spread, ns.smooth)
            if ns.publish:
                files = publish(Path(ns.sweep_dir), Path(ns.publish))
                print(f"[sweep] published {len(files)} files into {ns.publish}")
                result["published"] = files
            return result
        p = argparse.ArgumentParser(prog="python -m legged_manip.sweep", description=__doc__,
                                    formatter_class=argparse.RawDescriptionHelpFormatter)
        p.add_argument("sweep_file", help="sweep YAML (see sweeps/)")
        p.add_argument("--logs-dir", default=None, help="root of sweeps/<name>/ (overrides the file's logs_dir)")
        p.add_argument("--dry-run", action="store_true", help="check the runs and print their commands only")
        p.add_argument("--no-aggregate", action="store_true", help="skip the curves and table at the end")
        p.add_argument("--spread", choices=("minmax", "std"), default="minmax", help="shaded band across seeds")
        p.add_argument("--smooth", type=int, default=1, help="moving mean over this many iterations")
        ns = p.parse_args(argv)
        cfg = load_sweep(Path(ns.sweep_file), ns.logs_dir)
        outcome = run_sweep(cfg, dry_run=ns.dry_run)
        result: dict[str, Any] = {"sweep_dir": cfg.sweep_dir, "runs": outcome}
        if not ns.dry_run and not ns.no_aggregate and find_runs(cfg.sweep_dir):
            result.update(aggregate(cfg.sweep_dir, ns.spread, ns.smooth))
        failed = {k: v for k, v in outcome.items() if v.startswith("failed")}
        if failed:
            raise RunFailed("[sweep] failed runs: " + "; ".join(f"{k}: {v}" for k, v in failed.items()))
        return result
    except (SweepError, ConfigError) as err:
        raise SystemExit(f"error: {err}") from None


if __name__ == "__main__":
    os.environ.setdefault("PYTHONUNBUFFERED", "1")
    run_main(main)
