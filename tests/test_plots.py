"""Training curves: the title names the run, the penalty ramp is drawn, optional columns get panels when present."""

from __future__ import annotations

import csv
from pathlib import Path

import matplotlib
import pytest

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from legged_manip import plots

OLD_COLUMNS = ("iteration", "env_steps", "reward_manip", "reward_loco", "ee_error_cm", "episode_steps",
               "vel_error_per_step", "term_height", "term_tilt", "term_time_out", "penalty_scale")
"""A metrics.csv header from before the leg-smoothness and curriculum columns."""
COMMIT = "0123456789abcdef0123456789abcdef01234567"


def write_run(run_dir: Path, extra: dict[str, list[str]] | None = None, iterations: int = 5, params: bool = True,
              dirty: bool = False) -> Path:
    """A hand-made run directory: ``metrics.csv`` (``extra`` adds columns), ``params/train.yaml`` and
    ``git/commit.txt`` (left out with ``params=False``)."""
    run_dir.mkdir(parents=True, exist_ok=True)
    extra = extra or {}
    with open(run_dir / "metrics.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow([*OLD_COLUMNS, *extra])
        for it in range(iterations):
            ramp = min(1.0, (it + 1) / 4)
            w.writerow([it, (it + 1) * 32, 0.03, 0.022 - 0.004 * it, 50 - it, 10 + it, 1.9, 0.3, 0.7, 0.0, ramp,
                        *(col[it] for col in extra.values())])
    if params:
        (run_dir / "params").mkdir(exist_ok=True)
        (run_dir / "params" / "train.yaml").write_text("task: widow_go1\npreset: cpu\ndevice: cpu\n")
        (run_dir / "git").mkdir(exist_ok=True)
        note = "changes to tracked files: diff.patch\n M x.py\n" if dirty else "no changes to tracked files\n"
        (run_dir / "git" / "commit.txt").write_text(f"{COMMIT}\n{note}")
    return run_dir


def _panel_titles(fig: plt.Figure) -> list[str]:
    """Titles of the figure's visible panels."""
    return [ax.get_title() for ax in fig.axes if ax.get_visible() and ax.get_title()]


def test_title_names_task_preset_iterations_and_commit(tmp_path: Path) -> None:
    """The title reads the run's train.yaml, counts the metrics rows' iterations and shortens the commit."""
    run = write_run(tmp_path / "2024-01-01_00-00-00_quick", dirty=True)
    title = plots.run_title(run)
    assert title == ("2024-01-01_00-00-00_quick: widow_go1 | preset cpu | 5 iterations (160 env steps) | "
                     "commit 0123456789 + diff.patch")
    fig = plots.curves_figure(run)
    try:
        assert fig.get_suptitle() == title
    finally:
        plt.close(fig)
    clean = write_run(tmp_path / "clean", iterations=1)
    assert plots.run_title(clean).endswith("| 1 iteration (32 env steps) | commit 0123456789")


def test_title_tolerates_missing_and_broken_files(tmp_path: Path) -> None:
    """Without params/ and git/, or with unreadable ones, the title says unknown and the plot is still drawn."""
    bare = write_run(tmp_path / "bare", params=False)
    assert plots.run_title(bare) == "bare: task unknown | 5 iterations (160 env steps) | commit unknown"
    assert plots.plot_run(bare).is_file()
    broken = write_run(tmp_path / "broken")
    (broken / "params" / "train.yaml").write_text("task: [unclosed\n")
    (broken / "git" / "commit.txt").write_text("")
    assert plots.run_title(broken) == "broken: task unknown | 5 iterations (160 env steps) | commit unknown"
    (broken / "params" / "train.yaml").write_text("just a string\n")
    (broken / "git" / "commit.txt").write_text("fatal: not a git repository\n")
    assert plots.run_title(broken) == "broken: task unknown | 5 iterations (160 env steps) | commit unknown"
    assert plots.plot_run(broken).is_file()


def test_penalty_ramp_on_the_reward_panels(tmp_path: Path) -> None:
    """Both reward panels carry penalty_scale on a labelled right axis running from 0 to 1."""
    fig = plots.curves_figure(write_run(tmp_path / "run"))
    try:
        right = [ax for ax in fig.axes if ax.get_ylabel() == plots.PENALTY_COLUMN]
        assert len(right) == 2
        for ax in right:
            assert ax.get_ylim() == pytest.approx((0.0, 1.05))
            assert list(ax.get_lines()[0].get_ydata()) == pytest.approx([0.25, 0.5, 0.75, 1.0, 1.0])
        legends = [ax.get_legend() for ax in fig.axes if ax.get_title().startswith("Episode reward")]
        assert all("penalty scale (right axis)" in [t.get_text() for t in lg.get_texts()] for lg in legends)
    finally:
        plt.close(fig)


@pytest.mark.parametrize(("extra", "panels"), [
    ({}, 6),
    ({"leg_action_change": ["0.5", "0.4", "0.3", "0.3", "0.2"], "terrain_level": ["0", "0.5", "1", "1.5", "2"]}, 8),
    ({"leg_action_change": ["0.5", "0.4", "0.3", "0.3", "0.2"], "terrain_level": [""] * 5}, 7),  # curriculum off
])
def test_optional_columns_get_panels(tmp_path: Path, extra: dict[str, list[str]], panels: int) -> None:
    """Older files (no leg_action_change / terrain_level) draw the six panels; newer ones add theirs."""
    run = write_run(tmp_path / "run", extra=extra)
    fig = plots.curves_figure(run)
    try:
        titles = _panel_titles(fig)
        assert len(titles) == panels
        assert any(t.startswith("Leg action change") for t in titles) == ("leg_action_change" in extra)
        assert any(t.startswith("Terrain level") for t in titles) == (panels == 8)
    finally:
        plt.close(fig)
    assert plots.plot_run(run).stat().st_size > 10_000


def test_x_ticks_of_a_short_run_are_short(tmp_path: Path) -> None:
    """A run under 1 M samples (an interrupted ``make train``) labels its x ticks 200k, 400k, ..., not 200000, ...,
    which ran into each other."""
    run = write_run(tmp_path / "short", iterations=80)
    with open(run / "metrics.csv", newline="") as f:
        rows = list(csv.reader(f))
    for k, row in enumerate(rows[1:]):
        row[1] = str((k + 1) * 10_240)  # 819k samples at the end
    with open(run / "metrics.csv", "w", newline="") as f:
        csv.writer(f).writerows(rows)
    fig = plots.curves_figure(run)
    try:
        fig.canvas.draw()
        ax = next(a for a in fig.axes if a.get_title().startswith("Episode length"))
        low, high = ax.get_xlim()
        labels = [t.get_text() for t in ax.get_xticklabels() if low <= t.get_position()[0] <= high]
    finally:
        plt.close(fig)
    assert 3 <= len(labels) <= 6 and "400k" in labels and all(len(t) <= 5 for t in labels), labels
