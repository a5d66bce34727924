"""Ctrl-C during training saves a checkpoint, and ``--resume`` continues from it; a MuJoCo C worker that dies or
stops ends the run naming it, after a checkpoint that ``--resume`` continues.

The runs are tiny ``cpu-mujoco`` ones (MuJoCo C worlds, two worker processes): what is tested, the signals, the
checkpoints and the workers, is the same on either backend, and these start in seconds."""

from __future__ import annotations

import csv
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow  # builds the simulator, trains or starts processes (make test-fast skips it)


def _start_and_wait(run_dir: Path, ignore_sigint: bool = False, *extra: str) -> tuple[subprocess.Popen, Path]:
    """Start a tiny CPU run and return it, and the file its output goes to, once it has finished 3 iterations.

    ``ignore_sigint``: start it as a script's background job is started (``cmd &`` without job control), with
    SIGINT ignored, which Python would otherwise keep. ``extra``: more flags.
    """
    cmd = [sys.executable, "-m", "legged_manip.train", "widow_go1", "--preset", "cpu-mujoco", "--run-dir",
           str(run_dir), "--env.sim.num-envs", "4", "--env.sim.num-workers", "2", "--agent.num-steps-per-env", "4",
           "--agent.max-iterations", "100000", "--agent.save-interval", "100000", "--no-plot", *extra]
    log = run_dir.parent / "train.log"  # a file, not a pipe: nothing blocks on a full pipe while the test waits
    with open(log, "w") as out:
        proc = subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT, text=True,
                                preexec_fn=(lambda: signal.signal(signal.SIGINT, signal.SIG_IGN)) if ignore_sigint
                                else None)
    metrics = run_dir / "metrics.csv"

    def three_iterations() -> bool:
        return metrics.exists() and len(metrics.read_text().splitlines()) >= 4  # header + 3 iterations

    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and proc.poll() is None and not three_iterations():
        time.sleep(0.5)
    assert proc.poll() is None, log.read_text()[-2000:]
    if not three_iterations():
        _kill_and_fail(proc, f"no 3 iterations within 300 s:\n{log.read_text()[-2000:]}")
    return proc, log


def _kill_and_fail(proc: subprocess.Popen, message: str) -> None:
    """Kill ``proc`` (no run left training behind a failed test) and fail with ``message``."""
    proc.kill()
    proc.wait()
    pytest.fail(message)


def _wait_or_kill(proc: subprocess.Popen, timeout: float = 120) -> None:
    """Wait for ``proc`` to exit; one that does not within ``timeout`` is killed (no run left behind) and fails."""
    try:
        proc.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        _kill_and_fail(proc, f"the run did not exit within {timeout:.0f} s of the signal")


def _checkpoints(run_dir: Path) -> list[Path]:
    return sorted(run_dir.glob("model_*.pt"), key=lambda p: int(p.stem.split("_")[1]))


def test_sigterm_saves_a_checkpoint_and_exits_non_zero(tmp_path: Path) -> None:
    """A scheduler's stop (SIGTERM) saves the current iteration, prints the resume command, exits 128 + 15."""
    run_dir = tmp_path / "run"
    proc, log = _start_and_wait(run_dir)
    proc.send_signal(signal.SIGTERM)
    _wait_or_kill(proc)
    out = log.read_text()
    assert proc.returncode == 128 + signal.SIGTERM, out[-2000:]
    saved = _checkpoints(run_dir)
    assert saved and int(saved[-1].stem.split("_")[1]) >= 2, [p.name for p in saved]
    assert f"interrupted by SIGTERM: saved {saved[-1]}" in out
    assert f"python -m legged_manip.train --resume {run_dir}" in out


def test_sigint_saves_a_checkpoint_that_resume_continues(tmp_path: Path) -> None:
    """SIGINT saves and stops a run even one started with SIGINT ignored (``timeout -s INT`` on a background job),
    and ``--resume`` continues it."""
    run_dir = tmp_path / "run"
    proc, log = _start_and_wait(run_dir, ignore_sigint=True)
    metrics = run_dir / "metrics.csv"
    proc.send_signal(signal.SIGINT)
    _wait_or_kill(proc)
    # not 0: a script can tell an interrupted run from a finished one
    assert proc.returncode == 128 + signal.SIGINT, log.read_text()[-2000:]
    assert "interrupted by Ctrl-C (SIGINT)" in log.read_text()
    saved = _checkpoints(run_dir)
    assert saved and int(saved[-1].stem.split("_")[1]) >= 2, [p.name for p in saved]
    last = int(saved[-1].stem.split("_")[1])

    # Resume with fewer iterations left: lower max_iterations in the saved args so the test stays short.
    import dataclasses

    from legged_manip.runs import load_run_args, write_configs

    args = load_run_args(run_dir)
    write_configs(run_dir, dataclasses.replace(args, agent=dataclasses.replace(args.agent, max_iterations=last + 2)))
    done = subprocess.run([sys.executable, "-m", "legged_manip.train", "--resume", str(run_dir)],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    with open(metrics) as f:
        iterations = [int(r["iteration"]) for r in csv.DictReader(f)]
    assert iterations[-1] == last + 1
    assert f"iterations {last + 2} to {last + 2} of {last + 2}: 1 more iteration" in done.stdout
    # A finished run resumed without more iterations says so instead of training nothing silently
    again = subprocess.run([sys.executable, "-m", "legged_manip.train", "--resume", str(run_dir), "--no-plot"],
                           capture_output=True, text=True, timeout=300)
    assert again.returncode == 0, again.stderr[-2000:]
    assert f"already at {last + 2} iterations" in again.stdout and "--agent.max-iterations >" in again.stdout


def _worker_pids(pid: int) -> list[int]:
    """The child processes of ``pid`` (the MuJoCo C workers of a run)."""
    children = Path(f"/proc/{pid}/task/{pid}/children").read_text().split()
    return [int(c) for c in children]


def _resume_one_more(run_dir: Path, last: int) -> None:
    """``--resume`` with the saved args' max iterations lowered to ``last + 2``: it trains iteration ``last + 1``."""
    import dataclasses

    from legged_manip.runs import load_run_args, write_configs

    args = load_run_args(run_dir)
    write_configs(run_dir, dataclasses.replace(args, agent=dataclasses.replace(args.agent, max_iterations=last + 2)))
    done = subprocess.run([sys.executable, "-m", "legged_manip.train", "--resume", str(run_dir), "--no-plot"],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    assert f"iterations {last + 2} to {last + 2} of {last + 2}: 1 more iteration" in done.stdout


@pytest.mark.parametrize(("sig", "says"), [(signal.SIGKILL, "killed by SIGKILL"),
                                           (signal.SIGSTOP, "did not answer")], ids=["killed", "stopped"])
def test_a_failed_worker_ends_the_run_naming_it_after_a_checkpoint(tmp_path: Path, sig: int, says: str) -> None:
    """A worker killed or stopped mid-run: the run ends within 60 s, non-zero, naming the worker and its pid, with
    a checkpoint of the last finished iteration that ``--resume`` continues; no worker is left behind."""
    run_dir = tmp_path / "run"
    proc, log = _start_and_wait(run_dir, False, "--env.sim.worker-timeout-s", "4")
    workers = _worker_pids(proc.pid)
    assert len(workers) == 2, workers
    os.kill(workers[1], sig)
    t0 = time.monotonic()
    _wait_or_kill(proc, timeout=60)
    out = log.read_text()
    assert time.monotonic() - t0 < 60
    assert proc.returncode == 1, out[-2000:]  # a failure at run time (legged_manip/cli.py)
    assert f"MuJoCo worker 1 (pid {workers[1]})" in out and says in out, out[-2000:]
    saved = _checkpoints(run_dir)
    assert saved and f"saved {saved[-1]} (the last finished iteration)" in out, out[-2000:]
    last = int(saved[-1].stem.split("_")[1])
    with open(run_dir / "metrics.csv") as f:
        assert int(list(csv.DictReader(f))[-1]["iteration"]) == last  # the checkpoint is the last row's iteration
    for pid in workers:  # both workers are gone (the stopped one killed, the other closed)
        assert not Path(f"/proc/{pid}").exists() or "Z" in Path(f"/proc/{pid}/stat").read_text().split()[2]
    _resume_one_more(run_dir, last)
