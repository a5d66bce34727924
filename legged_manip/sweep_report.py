"""The report of a sweep: its curves (the paper's Figure 2) and final-value table, from the runs' ``metrics.csv``.

    python -m legged_manip.sweep aggregate <sweep-dir> [--spread minmax|std] [--smooth N] [--publish DIR]

:func:`aggregate` finds the run directories ``<variant>_seed<S>/`` of a sweep directory, draws ``curves.png`` and
``curves.svg`` (mean over seeds and a min-max or +-1 std band against environment steps) and writes ``summary.md``
(each run's last iteration, mean +- std over seeds per variant). It reads only the run directories; the scheduler
(:mod:`legged_manip.sweep`) calls it at the end of a sweep. :func:`publish` copies the report and every run's
metrics and configs (no checkpoints) into a folder of the repository, e.g. ``resources/results/<sweep>/``.
"""

from __future__ import annotations

import json
import math
import re
import shutil
from pathlib import Path
from typing import Any

import yaml

from confcheck import ConfigError
from legged_manip.runs import METRICS_FILE, read_metrics, read_sessions

DONE_FILE = "done"
"""Marker written into a run directory once its training finished every iteration."""
SWEEP_COPY = "sweep.yaml"
"""The resolved sweep file, kept in the sweep directory (the variant order of the aggregate comes from it)."""
RUN_DIR_RE = re.compile(r"^(?P<variant>.+)_seed(?P<seed>\d+)$")
"""Name of a run directory inside a sweep directory."""
CURVES = (("episode_vel_error", "Episode Vel Error"), ("episode_ee_error", "Episode EE Error [m]"))
"""The Figure 2 panels: metrics.csv column and title."""
SUMMARY_COLUMNS = (
    ("episode_vel_error", "Episode Vel Error", 2),
    ("episode_ee_error", "Episode EE Error [m]", 2),
    ("ee_error_cm", "EE error [cm]", 1),
    ("vel_error_per_step", "Vel error per step", 3),
    ("episode_steps", "Episode steps", 0),
    ("reward_loco", "Loco reward", 3),
    ("reward_manip", "Manip reward", 3),
)
"""Columns of ``summary.md``: metrics.csv column, header, decimals."""


class SweepError(ConfigError):
    """A sweep file or sweep directory that cannot be used; the message names the bad entry."""


def find_runs(sweep_dir: Path) -> dict[str, dict[int, Path]]:
    """Run directories with a ``metrics.csv`` by variant and seed (variants in the sweep file's order)."""
    if not sweep_dir.is_dir():
        raise SweepError(f"sweep directory {sweep_dir} does not exist")
    found: dict[str, dict[int, Path]] = {}
    for d in sorted(sweep_dir.iterdir()):
        m = RUN_DIR_RE.match(d.name)
        if d.is_dir() and m and (d / METRICS_FILE).is_file():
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
    data = read_metrics(run_dir / METRICS_FILE)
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
    per_run = ["", "## Runs", "", "| run | done | last iteration | env steps | training [min] | device | "
               + " | ".join(h for _, h, _ in SUMMARY_COLUMNS) + " |",
               "|" + "|".join("---" for _ in range(6 + len(SUMMARY_COLUMNS))) + "|"]
    commands = ["", "## Commands", ""]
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
            minutes = training_wall_s(s) / 60.0
            sessions = read_sessions(d)
            per_run.append(f"| {variant} seed {seed} | {done} | {its[-1]} | {steps[-1]:,.0f} | {_fmt(minutes, 1)} | "
                           f"{session_devices(sessions)} | " + " | ".join(cells) + " |")
            commands += [f"- {variant} seed {seed}: `{e['command']}` ({e.get('started', '?')}, "
                         f"{e.get('device_name', '?')})" for e in sessions if "command" in e]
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
    return "\n".join(lines + per_run + deployment_lines(sweep_dir)
                     + (commands if len(commands) > 3 else [])) + "\n", numbers


def training_wall_s(series: dict[str, list[float]]) -> float:
    """Training time [s] of a run: the sum over its iterations of the batch (env steps per iteration) over
    ``samples_per_s``, i.e. the time from the built env and runner to the last iteration's end in every session
    (building them is left out; each session's first iteration includes Warp's kernel compiles on a cold cache).
    NaN without data."""
    its, steps, rates = series.get("iteration", []), series.get("env_steps", []), series.get("samples_per_s", [])
    if not its or not rates:
        return float("nan")
    batch = steps[-1] / (its[-1] + 1)
    return sum(batch / r for r in rates if math.isfinite(r) and r > 0)


def session_devices(sessions: list[dict]) -> str:
    """The devices of a run's training sessions (:func:`legged_manip.runs.read_sessions`), e.g.
    ``NVIDIA H100 80GB HBM3``; ``?`` for a run without the record."""
    names = list(dict.fromkeys(str(e.get("device_name", "?")) for e in sessions))
    return ", ".join(names) if names else "?"


def _fmt(value: float, decimals: int) -> str:
    return "n/a" if not math.isfinite(value) else f"{value:,.{decimals}f}"


def _span(values: list[float], decimals: int) -> str:
    lo, hi = min(values), max(values)
    return _fmt(lo, decimals) if lo == hi else f"{_fmt(lo, decimals)}–{_fmt(hi, decimals)}"


LATENTS_DIR = "latents"
"""Folder of a sweep directory where ``python -m legged_manip.sweep evaluate`` writes ``latents.md`` / ``.json``."""


def deployment_lines(sweep_dir: Path) -> list[str]:
    """The summary's section on the runs in deployment mode, from ``<sweep-dir>/latents/latents.json`` (empty when
    the sweep was not evaluated): per run, its deployable latent's row (phi; mu for an expert run) and the gap."""
    path = sweep_dir / LATENTS_DIR / "latents.json"
    if not path.is_file():
        return []
    data = json.loads(path.read_text())
    gaps = {g["run"]: g for g in data.get("gaps", [])}
    cfg = data.get("config", {})
    lines = ["", "## Deployment mode", "",
             f"`python -m legged_manip.sweep evaluate`: {cfg.get('worlds', '?')} episodes per run, the task as "
             "trained, deterministic actions; latent from phi (mu for an expert run). Gap: phi's value minus mu's.", "",
             "| run | latent | vel error per step | EE error [cm] | episode steps | timed out | gap: vel error | "
             "gap: EE error [cm] |", "|---|---|---|---|---|---|---|---|"]
    for r in data.get("results", []):
        if r["latent"] != ("mu" if r["mode"] == "expert" else "phi"):
            continue
        g = gaps.get(r["run"])
        gap = (f"{g['vel_error_per_step']:+.3f} | {g['ee_error_cm']:+.1f}" if g else "- | -")
        lines.append(f"| {Path(r['run']).name} | {r['latent']} | {r['vel_error_per_step']:.3f} | "
                     f"{r['ee_error_cm']:.1f} | {r['episode_steps']:.0f} / {r['max_steps']} | "
                     f"{100 * r['timed_out']:.0f} % | {gap} |")
    return lines


PUBLISHED_RUN_FILES = (METRICS_FILE, DONE_FILE, "params/env.yaml", "params/agent.yaml", "params/train.yaml",
                       "params/sessions.yaml", "params/resumes.yaml", "git/commit.txt")
"""What :func:`publish` copies of each run (when present): its metrics, configs, sessions and code state; no
checkpoints, events or recordings."""
PUBLISHED_REPORT_FILES = ("summary.md", "curves.png", "curves.svg", SWEEP_COPY, f"{LATENTS_DIR}/latents.md",
                          f"{LATENTS_DIR}/latents.json")
"""What :func:`publish` copies of the sweep directory itself."""


def publish(sweep_dir: Path, target: Path) -> list[Path]:
    """Copy the sweep's report (:data:`PUBLISHED_REPORT_FILES`) and each run's :data:`PUBLISHED_RUN_FILES` into
    ``target`` (``target/<variant>_seed<S>/...``), replacing what an earlier publish put there; returns the files
    written. Run :func:`aggregate` first."""
    runs = find_runs(sweep_dir)
    if not (sweep_dir / "summary.md").is_file():
        raise SweepError(f"--publish: {sweep_dir} has no summary.md yet; aggregate it first")
    written = []
    for name in PUBLISHED_REPORT_FILES:
        if (sweep_dir / name).is_file():
            (target / name).parent.mkdir(parents=True, exist_ok=True)
            written.append(Path(shutil.copy2(sweep_dir / name, target / name)))
    for seeds in runs.values():
        for run_dir in seeds.values():
            out = target / run_dir.name
            if out.exists():
                shutil.rmtree(out)
            for rel in PUBLISHED_RUN_FILES:
                if (run_dir / rel).is_file():
                    (out / rel).parent.mkdir(parents=True, exist_ok=True)
                    written.append(Path(shutil.copy2(run_dir / rel, out / rel)))
    return written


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
