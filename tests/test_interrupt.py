"""Ctrl-C during training saves a checkpoint, and ``--resume`` continues from it."""

from __future__ import annotations

import csv
import signal
import subprocess
import sys
import time
from pathlib import Path


def test_sigint_saves_a_checkpoint_that_resume_continues(tmp_path: Path) -> None:
    run_dir = tmp_path / "run"
    cmd = [sys.executable, "-m", "legged_manip.train", "widow_go1", "--run-dir", str(run_dir),
           "--env.sim.num-envs", "2", "--agent.num-steps-per-env", "4", "--agent.max-iterations", "500",
           "--agent.save-interval", "1000", "--no-plot"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    metrics = run_dir / "metrics.csv"
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and proc.poll() is None:
        if metrics.exists() and len(metrics.read_text().splitlines()) >= 4:  # header + 3 iterations
            break
        time.sleep(0.5)
    assert proc.poll() is None, proc.stderr.read() if proc.stderr else ""
    proc.send_signal(signal.SIGINT)
    proc.wait(timeout=120)
    saved = sorted(run_dir.glob("model_*.pt"), key=lambda p: int(p.stem.split("_")[1]))
    assert saved and int(saved[-1].stem.split("_")[1]) >= 2, [p.name for p in saved]
    last = int(saved[-1].stem.split("_")[1])

    # Resume with fewer iterations left: lower max_iterations in the saved args so the test stays short.
    import dataclasses
    import pickle

    from legged_manip.runs import ARGS_FILE, load_run_args

    args = load_run_args(run_dir)
    args = dataclasses.replace(args, agent=dataclasses.replace(args.agent, max_iterations=last + 2))
    with open(run_dir / ARGS_FILE, "wb") as f:
        pickle.dump(args, f)
    done = subprocess.run([sys.executable, "-m", "legged_manip.train", "--resume", str(run_dir)],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    with open(metrics) as f:
        iterations = [int(r["iteration"]) for r in csv.DictReader(f)]
    assert iterations[-1] == last + 1
