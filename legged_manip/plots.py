"""Training curves from a run's ``metrics.csv``, titled with the run's task, preset, length and commit."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import yaml

from legged_manip.runs import METRICS_FILE, read_metrics

PANELS: tuple[tuple[tuple[str, ...], str], ...] = (
    (("episode_steps",), "Episode length [policy steps]"),
    (("vel_error_per_step",), "Velocity error per step [m/s + rad/s]"),
    (("ee_error_cm",), "EE error per step [cm]"),
    (("term_height", "term_tilt", "term_time_out"), "How episodes end [fraction]"),
    (("reward_loco",), "Episode reward, loco stream"),
    (("reward_manip",), "Episode reward, manip stream"),
)
"""Columns drawn in each panel, and its title. Errors are per step: episode sums also fall when episodes shorten."""
OPTIONAL_PANELS: tuple[tuple[tuple[str, ...], str], ...] = (
    (("leg_action_change",), "Leg action change per step |a_t - a_t-1|"),
    (("terrain_level",), "Terrain level (curriculum, mean over worlds)"),
)
"""Panels drawn only where ``metrics.csv`` has a finite value in their column (older files lack them)."""
PENALTY_COLUMN = "penalty_scale"
"""The weight of the negative reward terms (ramped in from 0 to 1), drawn on a right axis of the reward panels."""
REWARD_COLUMNS = ("reward_loco", "reward_manip")
"""Panels that get the penalty ramp."""


def _has_values(data: dict[str, list[float]], key: str) -> bool:
    """Whether column ``key`` holds at least one finite value."""
    return any(math.isfinite(v) for v in data.get(key, ()))


def _read_yaml(path: Path) -> dict[str, Any]:
    """The mapping in a YAML file; empty when the file is missing, unreadable or not a mapping."""
    try:
        loaded = yaml.safe_load(path.read_text())
    except (OSError, ValueError, yaml.YAMLError):
        return {}
    return loaded if isinstance(loaded, dict) else {}


def run_commit(run_dir: Path) -> str:
    """The commit a run started from, shortened, from ``git/commit.txt`` (``+ diff.patch`` where tracked files
    differed from it); ``"commit unknown"`` when the file is missing or holds no commit."""
    try:
        text = (Path(run_dir) / "git" / "commit.txt").read_text(errors="replace")
    except OSError:
        return "commit unknown"
    lines = text.splitlines()
    first = lines[0].strip() if lines else ""
    if not first or not all(c in "0123456789abcdefABCDEF" for c in first):
        return "commit unknown"
    dirty = any(line.startswith("changes to tracked files") for line in lines[1:3])
    return f"commit {first[:10]}" + (" + diff.patch" if dirty else "")


def run_title(run_dir: Path, data: dict[str, list[float]] | None = None) -> str:
    """One line naming the run: task, preset, iterations (and environment steps) in ``data`` (its metrics, read
    from ``metrics.csv`` when None), and commit. Missing or unreadable files leave their part out or unknown."""
    run_dir = Path(run_dir)
    if data is None:
        try:
            data = read_metrics(run_dir / METRICS_FILE)
        except (OSError, ValueError):
            data = {}
    train = _read_yaml(run_dir / "params" / "train.yaml")
    parts = [str(train.get("task") or "task unknown")]
    if train.get("preset"):
        parts.append(f"preset {train['preset']}")
    its = [v for v in data.get("iteration", ()) if math.isfinite(v)]
    n = int(max(its)) + 1 if its else len(next(iter(data.values()), ()))
    steps = [v for v in data.get("env_steps", ()) if math.isfinite(v)]
    parts.append(f"{n} iteration{'s' * (n != 1)}" + (f" ({_si(max(steps))} env steps)" if steps else ""))
    parts.append(run_commit(run_dir))
    return f"{run_dir.name}: " + " | ".join(parts)


def _si(x: float) -> str:
    """``x`` with a k/M/G suffix, 3 significant digits."""
    for div, suffix in ((1e9, "G"), (1e6, "M"), (1e3, "k")):
        if abs(x) >= div:
            return f"{x / div:.3g}{suffix}"
    return f"{x:.3g}"


def curves_figure(run_dir: Path) -> Any:
    """The matplotlib figure of :func:`plot_run` (the caller closes it): a title from :func:`run_title`, the
    :data:`PANELS`, those :data:`OPTIONAL_PANELS` the file has values for, and the penalty ramp on the reward
    panels' right axes."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    data = read_metrics(Path(run_dir) / METRICS_FILE)
    panels = PANELS + tuple(p for p in OPTIONAL_PANELS if all(_has_values(data, k) for k in p[0]))
    ncols = 3 if len(panels) <= 6 else 4
    fig, axes = plt.subplots(2, ncols, figsize=(4.4 * ncols, 6.8), squeeze=False)
    x = data.get("env_steps", [])
    for ax in axes.flat[len(panels):]:
        ax.set_visible(False)
    for ax, (keys, title) in zip(axes.flat, panels, strict=False):
        for key in keys:
            if data.get(key):
                ax.plot(x, data[key], marker=".", markersize=2, linewidth=1,
                        label=key.removeprefix("term_") if len(keys) > 1 else None)
        if len(keys) > 1:
            ax.legend(fontsize=8)
        if keys[0] in REWARD_COLUMNS and _has_values(data, PENALTY_COLUMN):
            _draw_penalty_ramp(ax, x, data[PENALTY_COLUMN])
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("environment steps")
        _short_x_ticks(ax)
        ax.grid(alpha=0.3)
    fig.suptitle(run_title(run_dir, data), fontsize=11)
    fig.tight_layout()
    return fig


def _short_x_ticks(ax: Any) -> None:
    """At most 5 x ticks labelled with a k/M/G suffix (``400k``, ``1.2M``): raw step counts such as ``400000`` run
    into each other in a panel this narrow."""
    from matplotlib.ticker import FuncFormatter, MaxNLocator

    ax.xaxis.set_major_locator(MaxNLocator(nbins=5, steps=[1, 2, 2.5, 5, 10]))
    ax.xaxis.set_major_formatter(FuncFormatter(lambda value, _pos: _si(value) if value else "0"))


def _draw_penalty_ramp(ax: Any, x: list[float], scale: list[float]) -> None:
    """``penalty_scale`` on a right axis of ``ax`` (0 to 1), labelled, with a legend."""
    right = ax.twinx()
    right.plot(x, scale, color="0.45", linestyle="--", linewidth=1.2, label="penalty scale (right axis)")
    right.set_ylim(0.0, 1.05)
    right.set_ylabel(PENALTY_COLUMN, fontsize=8, color="0.35")
    right.tick_params(axis="y", labelsize=7, colors="0.35")
    left = list(ax.get_lines())
    ax.legend([*left, *right.get_lines()], ["episode reward"] * len(left) + ["penalty scale (right axis)"],
              fontsize=7, loc="best")


def plot_run(run_dir: Path, filename: str = "curves.png") -> Path:
    """Draw the Figure-2 metrics and the stream rewards against environment steps; returns the PNG path."""
    import matplotlib.pyplot as plt

    fig = curves_figure(run_dir)
    out = Path(run_dir) / filename
    fig.savefig(out, dpi=100)
    plt.close(fig)
    return out
