"""Seeds x variants of a training run, and their aggregate curves (the paper's Figure 2) and final-value table.

    python -m legged_manip.sweep <sweep.yaml> [--logs-dir DIR] [--dry-run] [--no-aggregate]
    python -m legged_manip.sweep aggregate <sweep-dir> [--spread minmax|std] [--smooth N]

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
aggregate step runs at the end.
"""

from __future__ import annotations

import argparse
import csv
import datetime
import gc
import json
import math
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

from legged_manip import LOGS_DIR
from legged_manip.plots import read_metrics
from legged_manip.validation import ConfigError

DONE_FILE = "done"
"""Marker written into a run directory once its training finished every iteration."""
SWEEP_COPY = "sweep.yaml"
"""The resolved sweep file, kept in the sweep directory (the variant order of the aggregate comes from it)."""
RUN_DIR_RE = re.compile(r"^(?P<variant>.+)_seed(?P<seed>\d+)$")
"""Name of a run directory inside a sweep directory."""
NAME_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")
"""Allowed sweep and variant names (they become directory names)."""
SWEEP_KEYS = ("name", "task", "base", "variants", "seeds", "devices", "logs_dir")
"""Keys a sweep file may hold."""
RESERVED_FLAGS = ("--agent.seed", "--run-dir", "--logs-dir", "--run-name", "--resume")
"""Train flags the sweep sets itself; they may not appear in ``base`` or a variant."""
CURVES = (("episode_vel_error", "Episode Vel Error"), ("episode_ee_error", "Episode EE Error [m]"))
"""The Figure 2 panels: metrics.csv column and title."""
SUMMARY_COLUMNS = (
    ("episode_vel_error", "Episode Vel Error", 2),
    ("episode_ee_error", "Episode EE Error [m]", 2),
    ("ee_error_cm", "EE error [cm]", 1),
    ("episode_steps", "Episode steps", 0),
    ("reward_loco", "Loco reward", 3),
    ("reward_manip", "Manip reward", 3),
)
"""Columns of ``summary.md``: metrics.csv column, header, decimals."""


class SweepError(ConfigError):
    """A sweep file or sweep directory that cannot be used; the message names the bad entry."""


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
        """Every (variant, seed) run, variants outermost."""
        return [Run(variant=v, seed=s, overrides=o, cfg=self) for v, o in self.variants.items() for s in self.seeds]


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
    from legged_manip.train import check_device, parse_args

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


def last_iteration(run_dir: Path) -> int | None:
    """The highest iteration in ``run_dir/metrics.csv`` (None when there is none)."""
    path = run_dir / "metrics.csv"
    if not path.is_file():
        return None
    with open(path, newline="") as f:
        its = [int(float(r["iteration"])) for r in csv.DictReader(f) if r.get("iteration") not in (None, "")]
    return max(its) if its else None


def is_finished(run_dir: Path, max_iterations: int) -> bool:
    """Whether the run has a ``done`` marker, or a ``metrics.csv`` reaching ``max_iterations`` and a checkpoint."""
    if (run_dir / DONE_FILE).is_file():
        return True
    last = last_iteration(run_dir)
    return last is not None and last >= max_iterations - 1 and any(run_dir.glob("model_*.pt"))


def write_done(run_dir: Path, argv: Sequence[str], max_iterations: int, seconds: float) -> None:
    """Write the ``done`` marker (JSON: the command line, the iterations, when, how long)."""
    info = {"argv": list(argv), "max_iterations": max_iterations, "last_iteration": last_iteration(run_dir),
            "finished": datetime.datetime.now().isoformat(timespec="seconds"), "seconds": round(seconds, 1)}
    (run_dir / DONE_FILE).write_text(json.dumps(info, indent=2) + "\n")


def _prepare(run: Run, max_iterations: int, dry_run: bool = False) -> list[str] | None:
    """The train command line that (re)starts ``run``; None when it is finished (``dry_run``: change nothing)."""
    run_dir = run.run_dir
    if is_finished(run_dir, max_iterations):
        if not (run_dir / DONE_FILE).is_file() and not dry_run:
            write_done(run_dir, run.train_argv(), max_iterations, 0.0)
        return None
    from legged_manip.train import ARGS_FILE

    if (run_dir / ARGS_FILE).is_file() and any(run_dir.glob("model_*.pt")):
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


def _run_subprocess(run: Run, argv: list[str]) -> None:
    """Train one run as a ``python -m legged_manip.train`` subprocess, its output in ``<run>.log``."""
    log = run.cfg.sweep_dir / f"{run.name}.log"
    with open(log, "a") as f:
        f.write(f"$ python -m legged_manip.train {' '.join(argv)}\n")
        f.flush()
        env = {**os.environ, "PYTHONUNBUFFERED": "1"}
        proc = subprocess.run([sys.executable, "-m", "legged_manip.train", *argv], stdout=f,
                              stderr=subprocess.STDOUT, env=env, check=False)
    if proc.returncode != 0:
        raise RuntimeError(f"exit status {proc.returncode}; see {log}")


def run_sweep(cfg: SweepCfg, dry_run: bool = False) -> dict[str, str]:
    """Train every unfinished run of ``cfg``; returns each run's outcome (``done``, ``skipped``, ``failed: ...``)."""
    max_its = check_runs(cfg, dry_run)
    if not dry_run:
        cfg.sweep_dir.mkdir(parents=True, exist_ok=True)
        copy = {"name": cfg.name, "task": cfg.task, "base": cfg.base, "variants": cfg.variants, "seeds": cfg.seeds,
                "devices": cfg.devices, "logs_dir": cfg.logs_dir}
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
    print(f"[sweep] {cfg.sweep_dir}: {total} of {len(outcome) + total} runs to train"
          + (f" on {len(cfg.devices)} devices" if parallel else ""), flush=True)
    lock = threading.Lock()

    def work(device: str | None) -> None:
        while True:
            try:
                run, prep = todo.get_nowait()
            except queue.Empty:
                return
            argv = prep if prep[0] == "--resume" else [*run.train_argv(device), *prep]
            with lock:
                print(f"[sweep] {run.name}: python -m legged_manip.train {' '.join(argv)}", flush=True)
            if dry_run:
                outcome[run.name] = "dry run"
                continue
            t0 = time.perf_counter()
            try:
                (_run_subprocess if parallel else _run_in_process)(run, argv)
            except KeyboardInterrupt:
                raise
            except (Exception, SystemExit) as err:  # one failed run does not stop the others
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
                    raise SystemExit(f"[sweep] {run.name} stopped early; run the sweep again to resume it")

    if parallel:
        threads = [threading.Thread(target=work, args=(d,), daemon=True) for d in cfg.devices]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
    else:
        work(cfg.devices[0] if cfg.devices else None)
    return outcome


# ------------------------------------------------------------------------------------------------------------------
# Aggregate
# ------------------------------------------------------------------------------------------------------------------
def find_runs(sweep_dir: Path) -> dict[str, dict[int, Path]]:
    """Run directories with a ``metrics.csv`` by variant and seed (variants in the sweep file's order)."""
    if not sweep_dir.is_dir():
        raise SweepError(f"sweep directory {sweep_dir} does not exist")
    found: dict[str, dict[int, Path]] = {}
    for d in sorted(sweep_dir.iterdir()):
        m = RUN_DIR_RE.match(d.name)
        if d.is_dir() and m and (d / "metrics.csv").is_file():
            found.setdefault(m["variant"], {})[int(m["seed"])] = d
    order: list[str] = []
    if (sweep_dir / SWEEP_COPY).is_file():
        try:
            order = list((yaml.safe_load((sweep_dir / SWEEP_COPY).read_text()) or {}).get("variants", {}))
        except (yaml.YAMLError, AttributeError):
            order = []
    names = [v for v in order if v in found] + sorted(v for v in found if v not in order)
    return {v: dict(sorted(found[v].items())) for v in names}


def run_series(run_dir: Path, smooth: int = 1) -> dict[str, list[float]]:
    """A run's metrics by iteration (repeated iterations after a resume: the last row wins), optionally smoothed."""
    data = read_metrics(run_dir / "metrics.csv")
    if not data:
        return {}
    rows: dict[int, int] = {}
    for k, it in enumerate(data["iteration"]):
        if math.isfinite(it):
            rows[int(it)] = k
    order = [rows[it] for it in sorted(rows)]
    out = {col: [values[k] for k in order] for col, values in data.items()}
    if smooth > 1:
        for col, _ in CURVES:
            if col in out:
                out[col] = _moving_mean(out[col], smooth)
    return out


def _moving_mean(values: list[float], window: int) -> list[float]:
    """Trailing mean over the finite values of the last ``window`` entries."""
    out = []
    for k in range(len(values)):
        chunk = [v for v in values[max(0, k - window + 1): k + 1] if math.isfinite(v)]
        out.append(sum(chunk) / len(chunk) if chunk else float("nan"))
    return out


def _stats(values: list[float]) -> tuple[float, float, float, float, int]:
    """Mean, sample std (0 for one value), min, max and count of the finite ``values``."""
    v = [x for x in values if math.isfinite(x)]
    if not v:
        return (float("nan"),) * 4 + (0,)  # type: ignore[return-value]
    mean = sum(v) / len(v)
    std = math.sqrt(sum((x - mean) ** 2 for x in v) / (len(v) - 1)) if len(v) > 1 else 0.0
    return mean, std, min(v), max(v), len(v)


def _last_finite(values: list[float]) -> tuple[float, bool]:
    """The last finite value and whether it is the last entry (False: the last iteration had no value)."""
    for k in range(len(values) - 1, -1, -1):
        if math.isfinite(values[k]):
            return values[k], k == len(values) - 1
    return float("nan"), False


def plot_sweep(sweep_dir: Path, runs: dict[str, dict[int, Path]], spread: str = "minmax",
               smooth: int = 1) -> tuple[Path, Path]:
    """Figure 2: mean over seeds and the spread (min-max or +-std) against environment steps; PNG and SVG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(CURVES), figsize=(5.5 * len(CURVES), 3.8))
    for color, (variant, seeds) in zip(plt.rcParams["axes.prop_cycle"].by_key()["color"] * 10, runs.items(),
                                       strict=False):
        series = [run_series(d, smooth) for d in seeds.values()]
        series = [s for s in series if s.get("iteration")]
        if not series:
            continue
        n = min(len(s["iteration"]) for s in series)  # the iterations every seed reached
        x = series[0]["env_steps"][:n]
        for ax, (col, _) in zip(axes, CURVES, strict=True):
            stats = [_stats([s.get(col, [float("nan")] * n)[k] for s in series]) for k in range(n)]
            mean = [st[0] for st in stats]
            if spread == "std":
                lo, hi = [m - st[1] for m, st in zip(mean, stats, strict=True)], \
                    [m + st[1] for m, st in zip(mean, stats, strict=True)]
            else:
                lo, hi = [st[2] for st in stats], [st[3] for st in stats]
            ax.plot(x, mean, color=color, label=f"{variant} ({len(series)} seed{'' if len(series) == 1 else 's'})")
            if len(series) > 1:
                ax.fill_between(x, lo, hi, color=color, alpha=0.2, linewidth=0)
    for ax, (_, title) in zip(axes, CURVES, strict=True):
        ax.set_title(title)
        ax.set_xlabel("environment steps")
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8)
    band = "min–max" if spread == "minmax" else "±1 std"
    fig.suptitle(f"{sweep_dir.name}: mean over seeds (line), {band} over seeds (band)"
                 + (f", {smooth}-iteration moving mean" if smooth > 1 else ""), fontsize=10)
    fig.tight_layout()
    png, svg = sweep_dir / "curves.png", sweep_dir / "curves.svg"
    fig.savefig(png, dpi=120)
    fig.savefig(svg)
    plt.close(fig)
    return png, svg


def summary_markdown(sweep_dir: Path, runs: dict[str, dict[int, Path]]) -> tuple[str, dict[str, Any]]:
    """The Markdown table of the final values (mean +- std over seeds per variant) and the numbers in it."""
    head = ["variant", "seeds", "last iteration", "env steps", *[h for _, h, _ in SUMMARY_COLUMNS]]
    lines = [f"# {sweep_dir.name}: final values", "",
             "Mean ± sample std over seeds of each run's last iteration in `metrics.csv`.", "",
             "| " + " | ".join(head) + " |", "|" + "|".join("---" for _ in head) + "|"]
    per_run = ["", "## Runs", "", "| run | done | last iteration | env steps | "
               + " | ".join(h for _, h, _ in SUMMARY_COLUMNS) + " |",
               "|" + "|".join("---" for _ in range(4 + len(SUMMARY_COLUMNS))) + "|"]
    numbers: dict[str, Any] = {}
    stale = False
    for variant, seeds in runs.items():
        finals: dict[str, list[float]] = {col: [] for col, _, _ in SUMMARY_COLUMNS}
        its, steps = [], []
        for seed, d in seeds.items():
            s = run_series(d)
            if not s.get("iteration"):
                continue
            its.append(int(s["iteration"][-1]))
            steps.append(s["env_steps"][-1])
            cells = []
            for col, _, dec in SUMMARY_COLUMNS:
                value, current = _last_finite(s.get(col, []))
                stale |= not current and math.isfinite(value)
                finals[col].append(value)
                cells.append(_fmt(value, dec) + ("" if current or not math.isfinite(value) else "*"))
            done = "yes" if (d / DONE_FILE).is_file() else "no"
            per_run.append(f"| {variant} seed {seed} | {done} | {its[-1]} | {steps[-1]:,.0f} | "
                           + " | ".join(cells) + " |")
        if not its:
            continue
        row = [variant, str(len(its)), _span([float(i) for i in its], 0), _span(steps, 0)]
        numbers[variant] = {"seeds": sorted(seeds), "iterations": its}
        for col, _, dec in SUMMARY_COLUMNS:
            mean, std, _, _, n = _stats(finals[col])
            numbers[variant][col] = {"mean": mean, "std": std, "n": n}
            row.append("n/a" if n == 0 else _fmt(mean, dec) if n == 1 else f"{_fmt(mean, dec)} ± {_fmt(std, dec)}")
        lines.append("| " + " | ".join(row) + " |")
    if stale:
        per_run += ["", "\\* the last iteration had no finished episode; the last iteration that had one is shown."]
    return "\n".join(lines + per_run) + "\n", numbers


def _fmt(value: float, decimals: int) -> str:
    return "n/a" if not math.isfinite(value) else f"{value:,.{decimals}f}"


def _span(values: list[float], decimals: int) -> str:
    lo, hi = min(values), max(values)
    return _fmt(lo, decimals) if lo == hi else f"{_fmt(lo, decimals)}–{_fmt(hi, decimals)}"


def aggregate(sweep_dir: Path, spread: str = "minmax", smooth: int = 1) -> dict[str, Any]:
    """Draw ``curves.png``/``curves.svg`` and write ``summary.md`` in ``sweep_dir``; returns the paths and numbers."""
    if spread not in ("minmax", "std"):
        raise SweepError(f"--spread: {spread!r} is not one of ['minmax', 'std']")
    if smooth < 1:
        raise SweepError(f"--smooth: {smooth} must be >= 1")
    runs = find_runs(sweep_dir)
    if not runs:
        raise SweepError(f"{sweep_dir} holds no run directories <variant>_seed<S>/ with a metrics.csv")
    png, svg = plot_sweep(sweep_dir, runs, spread, smooth)
    text, numbers = summary_markdown(sweep_dir, runs)
    md = sweep_dir / "summary.md"
    md.write_text(text)
    print(text)
    print(f"[sweep] wrote {png}, {svg}, {md}")
    return {"png": png, "svg": svg, "summary": md, "variants": numbers}


def main(argv: list[str] | None = None) -> dict[str, Any]:
    """Command-line entry point: run a sweep file (then aggregate), or ``aggregate`` a sweep directory."""
    argv = sys.argv[1:] if argv is None else argv
    try:
        if argv[:1] == ["aggregate"]:
            p = argparse.ArgumentParser(prog="python -m legged_manip.sweep aggregate",
                                        description="Curves and final-value table of a sweep directory.")
            p.add_argument("sweep_dir", help="logs/sweeps/<name>")
            p.add_argument("--spread", choices=("minmax", "std"), default="minmax", help="shaded band across seeds")
            p.add_argument("--smooth", type=int, default=1, help="moving mean over this many iterations")
            ns = p.parse_args(argv[1:])
            return aggregate(Path(ns.sweep_dir), ns.spread, ns.smooth)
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
            raise SystemExit("[sweep] failed runs: " + "; ".join(f"{k}: {v}" for k, v in failed.items()))
        return result
    except (SweepError, ConfigError) as err:
        raise SystemExit(f"error: {err}") from None


if __name__ == "__main__":
    os.environ.setdefault("PYTHONUNBUFFERED", "1")
    main()
