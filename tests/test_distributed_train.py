"""``torchrun`` over the training CLI on the CPU (gloo): one run directory, written by rank 0 only."""

from __future__ import annotations

import csv
import shutil
import socket
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow  # builds the simulator, trains or starts processes (make test-fast skips it)

TORCHRUN = Path(sys.executable).with_name("torchrun")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.skipif(not TORCHRUN.exists() and shutil.which("torchrun") is None, reason="torchrun not installed")
def test_torchrun_two_cpu_ranks(tmp_path: Path) -> None:
    run_dir = tmp_path / "run"
    cmd = [str(TORCHRUN if TORCHRUN.exists() else shutil.which("torchrun")), "--nproc_per_node=2",
           f"--master_port={_free_port()}", "-m", "legged_manip.train", "widow_go1", "--preset", "cpu",
           "--run-dir", str(run_dir), "--env.sim.num-envs", "2", "--agent.num-steps-per-env", "8",
           "--agent.max-iterations", "2", "--no-plot"]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    assert sorted(p.name for p in run_dir.glob("model_*.pt")) == ["model_0.pt", "model_1.pt"]
    assert len(list(run_dir.glob("events.out.tfevents.*"))) == 1  # one writer: rank 0's
    with open(run_dir / "metrics.csv") as f:
        rows = list(csv.DictReader(f))
    assert [int(r["iteration"]) for r in rows] == [0, 1]
    assert int(rows[0]["env_steps"]) == 2 * 2 * 8  # both ranks' samples
