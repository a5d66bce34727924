"""Training curves from a run's ``metrics.csv``."""

from __future__ import annotations

import csv
from pathlib import Path

PANELS = (
    ("episode_vel_error", "Episode Vel Error"),
    ("episode_ee_error", "Episode EE Error [m]"),
    ("reward_loco", "Episode reward, loco stream"),
    ("reward_manip", "Episode reward, manip stream"),
)


def read_metrics(path: Path) -> dict[str, list[float]]:
    """Columns of a ``metrics.csv`` as float lists (empty cells become NaN)."""
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        return {}
    return {k: [float(r[k]) if r.get(k) not in (None, "") else float("nan") for r in rows] for k in rows[0]}


def plot_run(run_dir: Path, filename: str = "curves.png") -> Path:
    """Draw the Figure-2 metrics and the stream rewards against environment steps; returns the PNG path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    data = read_metrics(Path(run_dir) / "metrics.csv")
    fig, axes = plt.subplots(1, len(PANELS), figsize=(4 * len(PANELS), 3.2))
    for ax, (key, title) in zip(axes, PANELS, strict=True):
        if data.get(key):
            ax.plot(data["env_steps"], data[key], marker=".")
        ax.set_title(title)
        ax.set_xlabel("environment steps")
        ax.grid(alpha=0.3)
    fig.tight_layout()
    out = Path(run_dir) / filename
    fig.savefig(out, dpi=100)
    plt.close(fig)
    return out
