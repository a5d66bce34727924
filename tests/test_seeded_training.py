"""A seeded run learns the same every time: the guard for any change to how the CPU training loop is scheduled
(worker processes, threads, overlap), which must leave the samples and the updates as they are."""

from __future__ import annotations

import csv
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow  # builds the simulator, trains or starts processes (make test-fast skips it)

TIMING_COLUMNS = {"samples_per_s"}
"""Columns that measure the machine, not the learning."""


def _metrics(run: Path, workers: int, seed: int) -> list[dict[str, str]]:
    cmd = [sys.executable, "-m", "legged_manip.train", "widow_go1", "--preset", "cpu-mujoco", "--run-dir", str(run),
           "--env.sim.num-envs", "8", "--agent.num-steps-per-env", "8", "--agent.max-iterations", "3",
           "--env.sim.num-workers", str(workers), "--agent.seed", str(seed), "--torch-threads", "1", "--no-plot"]
    subprocess.run(cmd, check=True, capture_output=True, text=True, timeout=300)
    with open(run / "metrics.csv") as f:
        return [{k: v for k, v in row.items() if k not in TIMING_COLUMNS} for row in csv.DictReader(f)]


def test_a_seeded_cpu_run_repeats_to_the_last_digit(tmp_path: Path) -> None:
    """Two runs of one seed on two worker processes write the same metrics (losses, rewards, episode statistics)
    to the last printed digit; the worlds stepped in the training process give the same too, and another seed does
    not. (torch's thread count is fixed: another count sums in another order, about 1e-8 apart after one update.)"""
    a = _metrics(tmp_path / "a", workers=2, seed=1)
    b = _metrics(tmp_path / "b", workers=2, seed=1)
    assert len(a) == 3 and a == b
    assert _metrics(tmp_path / "c", workers=1, seed=1) == a
    other = _metrics(tmp_path / "d", workers=2, seed=2)
    assert [r["surrogate_loss"] for r in other] != [r["surrogate_loss"] for r in a]
