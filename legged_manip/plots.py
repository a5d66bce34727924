"""Training curves from a run's ``metrics.csv``."""

from __future__ import annotations

from pathlib import Path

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


def plot_run(run_dir: Path, filename: str = "curves.png") -> Path:
    """Draw the Figure-2 metrics and the stream rewards against environment steps; returns the PNG path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    data = read_metrics(Path(run_dir) / METRICS_FILE)
    fig, axes = plt.subplots(2, 3, figsize=(13, 6.4))
    for ax, (keys, title) in zip(axes.flat, PANELS, strict=True):
        for key in keys:
            if data.get(key):
                ax.plot(data["env_steps"], data[key], marker=".", markersize=2, linewidth=1,
                        label=key.removeprefix("term_") if len(keys) > 1 else None)
        if len(keys) > 1:
            ax.legend(fontsize=8)
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("environment steps")
        ax.grid(alpha=0.3)
    fig.tight_layout()
    out = Path(run_dir) / filename
    fig.savefig(out, dpi=100)
    plt.close(fig)
    return out
