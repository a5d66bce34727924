"""The MuJoCo C worker processes: a suspension of the training process (Ctrl-Z, a stopped process group) is no
worker's fault, whichever worker's answer it was waiting for."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from legged_manip.sim import mujoco_chunks
from legged_manip.sim.mujoco_chunks import ChunkIO, WorkerFailure, WorldChunks

pytestmark = pytest.mark.slow  # builds the simulator, trains or starts processes (make test-fast skips it)

BALL = "<mujoco><worldbody><body><freejoint/><geom size='0.1'/></body></worldbody></mujoco>"


def _chunks(workers: int, timeout_s: float) -> WorldChunks:
    models = [mujoco.MjModel.from_xml_string(BALL) for _ in range(4)]
    io = ChunkIO(raw={}, targets=np.zeros((4, 0)), fingers=np.zeros((4, 2)), unstable=np.zeros(4, np.uint8),
                 act_idx=np.zeros(0, int), finger_act_idx=np.zeros(0, int), substeps=1)
    return WorldChunks(models, io, workers, timeout_s=timeout_s)


class JumpingClock:
    """``time.monotonic`` that jumps ``jump`` seconds at its ``at``-th reading, as the clock of a process that was
    stopped there and continued."""

    def __init__(self, at: int, jump: float) -> None:
        self.readings, self.at, self.jump, self.offset = 0, at, jump, 0.0
        self.real = mujoco_chunks.time.monotonic

    def __call__(self) -> float:
        self.readings += 1
        if self.readings == self.at:
            self.offset += self.jump
        return self.real() + self.offset


@pytest.mark.parametrize("at", [3, 5], ids=["while waiting for worker 0", "while waiting for worker 1"])
def test_a_suspension_longer_than_the_timeout_is_no_workers_fault(monkeypatch: pytest.MonkeyPatch, at: int) -> None:
    """The training process stopped for 100 s (clock jump) during a call with a 5 s timeout: both workers' answers
    are read, wherever the jump falls (a suspension while waiting for the first worker used to move only that
    worker's deadline, and the second worker, whose answer was already in, was reported as not answering)."""
    chunks = _chunks(workers=2, timeout_s=5.0)
    try:
        assert chunks.call("contacts") == [0, 0]
        monkeypatch.setattr(mujoco_chunks, "_clock", JumpingClock(at=at, jump=100.0))
        assert chunks.call("contacts") == [0, 0]
    finally:
        chunks.close()


def test_a_worker_that_does_not_answer_still_times_out(monkeypatch: pytest.MonkeyPatch) -> None:
    """Time that passes while this process runs (no gap between two readings longer than the suspension gap) is the
    worker's: a stopped worker is reported after the timeout, naming it and its state."""
    import os
    import signal

    chunks = _chunks(workers=2, timeout_s=1.0)
    try:
        os.kill(chunks.pids[1], signal.SIGSTOP)
        with pytest.raises(WorkerFailure, match=r"worker 1 .* did not answer contacts within 1 s"):
            chunks.call("contacts")
    finally:
        chunks.close()
