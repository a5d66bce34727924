"""Chunks of MuJoCo C worlds, stepped in this process or in a worker process each (the ``mujoco`` backend's engine).

MuJoCo's Python bindings keep the GIL while ``mj_step`` runs, so threads of one process step one world at a time;
:class:`WorldChunks` therefore forks one worker process per chunk of worlds (``SimCfg.num_workers`` of them) when
there is more than one. Every array a chunk reads (joint targets, finger targets) or writes (the raw MuJoCo arrays
the views are computed from, the instability flags) lives in memory shared with the main process, so a step sends
one short message to each worker and waits for its answer. Imports numpy and mujoco only.
"""

from __future__ import annotations

import mmap
import multiprocessing as mp
import os
import signal
import sys
import time
import traceback
import weakref
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np


def shared_array(shape: tuple[int, ...], dtype: Any = np.float64) -> np.ndarray:
    """A zeroed array in anonymous shared memory: a forked process sees and writes the same bytes."""
    dtype = np.dtype(dtype)
    size = max(1, int(np.prod(shape)) * dtype.itemsize)
    return np.frombuffer(mmap.mmap(-1, size), dtype=dtype, count=int(np.prod(shape))).reshape(shape)


def raw_shapes(m: mujoco.MjModel) -> dict[str, tuple[int, ...]]:
    """Per-world shapes of the MuJoCo arrays a step copies out (``*_pre``: at the start of the last physics step)."""
    return {"qpos": (m.nq,), "qvel": (m.nv,), "xpos": (m.nbody, 3), "xquat": (m.nbody, 4), "xipos": (m.nbody, 3),
            "xmat": (m.nbody, 9), "cvel": (m.nbody, 6), "subtree_com": (m.nbody, 3), "site_xpos": (m.nsite, 3),
            "cvel_pre": (m.nbody, 6), "subtree_pre": (m.nbody, 3), "site_pre": (m.nsite, 3),
            "sensordata": (m.nsensordata,), "actuator_force": (m.nu,)}


_INSTABILITY_WARNINGS = (int(mujoco.mjtWarning.mjWARN_BADQPOS), int(mujoco.mjtWarning.mjWARN_BADQVEL),
                         int(mujoco.mjtWarning.mjWARN_BADQACC))
"""MuJoCo's warnings of a world it could not integrate and reset."""


def _instability_warnings(d: mujoco.MjData) -> int:
    """How often MuJoCo has reset ``d`` for a bad position, velocity or acceleration since the counters were zeroed
    (by the step, or by MuJoCo's own reset of the data)."""
    return sum(int(d.warning[k].number) for k in _INSTABILITY_WARNINGS)


@dataclass
class ChunkIO:
    """The shared arrays of every world (first axis: the world) and the actuator indices a chunk needs."""

    raw: dict[str, np.ndarray]
    """Raw MuJoCo arrays copied out after each step or reset (:func:`raw_shapes`)."""
    targets: np.ndarray
    """(N, A) joint targets of the PD actuators [rad]."""
    fingers: np.ndarray
    """(N, 2) finger targets [m]."""
    unstable: np.ndarray
    """(N,) uint8: MuJoCo reported the world unstable in the last step."""
    act_idx: np.ndarray
    """Actuator ids of the PD joints, in the order of ``targets``' columns."""
    finger_act_idx: np.ndarray
    """Actuator ids of the two finger servos."""
    substeps: int
    """Physics steps per policy step."""


def _warn(message: str) -> None:
    """MuJoCo's warnings to stderr, instead of its default, which also appends them to ``MUJOCO_LOG.TXT`` in the
    working directory (an unstable world is counted by the backend and reset by the env)."""
    print(f"MuJoCo: {message}", file=sys.stderr, flush=True)


class Chunk:
    """Some worlds of the batch: one MjModel and one MjData each, stepped one after the other."""

    def __init__(self, worlds: Sequence[int], models: Sequence[mujoco.MjModel], io: ChunkIO) -> None:
        """Own the worlds ``worlds`` (global indices), whose models are ``models[w]``."""
        mujoco.set_mju_user_warning(_warn)
        self.worlds = [int(w) for w in worlds]
        self.models = {w: models[w] for w in self.worlds}
        self.datas = {w: mujoco.MjData(models[w]) for w in self.worlds}
        self.io = io

    def _copy_raw(self, w: int, before_last: bool) -> None:
        d, raw = self.datas[w], self.io.raw
        if before_last:
            raw["cvel_pre"][w], raw["subtree_pre"][w], raw["site_pre"][w] = d.cvel, d.subtree_com, d.site_xpos
            raw["sensordata"][w], raw["actuator_force"][w] = d.sensordata, d.actuator_force
            return
        raw["qpos"][w], raw["qvel"][w], raw["xpos"][w], raw["xquat"][w] = d.qpos, d.qvel, d.xpos, d.xquat
        raw["xipos"][w], raw["xmat"][w], raw["cvel"][w] = d.xipos, d.xmat, d.cvel
        raw["subtree_com"][w], raw["site_xpos"][w] = d.subtree_com, d.site_xpos

    def _update_kinematics(self, w: int) -> None:
        """Bring world ``w``'s body positions and velocities up to its ``qpos`` and ``qvel`` and copy them out."""
        m, d = self.models[w], self.datas[w]
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        mujoco.mj_comVel(m, d)
        self._copy_raw(w, before_last=False)

    def step(self) -> None:
        """One policy step of every world: targets in, ``substeps`` physics steps, the arrays out."""
        io = self.io
        for w in self.worlds:
            m, d = self.models[w], self.datas[w]
            d.ctrl[io.act_idx] = io.targets[w]
            d.ctrl[io.finger_act_idx] = io.fingers[w]
            for k in _INSTABILITY_WARNINGS:
                d.warning[k].number = 0
            mujoco.mj_step(m, d, io.substeps)
            # MuJoCo resets a world it cannot integrate (a bad position, velocity or acceleration: its data, warnings
            # included) and then counts the warning; a world's clock going back to 0 would miss a fresh world's
            io.unstable[w] = _instability_warnings(d) > 0
            # MuJoCo's kinematics are those at the start of the last physics step: the foot velocities before it,
            # and the contact forces and actuator torques of that step
            self._copy_raw(w, before_last=True)
            self._update_kinematics(w)

    def set_state(self, worlds: np.ndarray, qpos: np.ndarray, qvel: np.ndarray) -> None:
        """Set ``qpos`` / ``qvel`` (rows in the order of ``worlds``) of the chunk's worlds among ``worlds``; clear
        the solver's warm start; the finger servos take their current targets."""
        for row, w in enumerate(worlds):
            if w in self.datas:
                d = self.datas[w]
                d.qpos[:], d.qvel[:] = qpos[row], qvel[row]
                d.qacc_warmstart[:] = 0.0
                d.ctrl[self.io.finger_act_idx] = self.io.fingers[w]
                self._update_kinematics(w)

    def add_root_velocity(self, worlds: np.ndarray, delta: np.ndarray) -> None:
        """Add ``delta`` (k, 2) to the horizontal root velocity of the chunk's worlds among ``worlds``."""
        for row, w in enumerate(worlds):
            if w in self.datas:
                self.datas[w].qvel[0:2] += delta[row]

    def set_friction(self, geoms: np.ndarray, values: np.ndarray) -> None:
        """Sliding friction ``values[w]`` on the geoms ``geoms`` of every world of the chunk."""
        for w, m in self.models.items():
            m.geom_friction[geoms, 0] = values[w]

    def set_inertia(self, bodies: np.ndarray, mass: np.ndarray, ipos: np.ndarray, inertia: np.ndarray,
                    iquat: np.ndarray) -> None:
        """Inertial parameters (per world and body of ``bodies``: mass, COM, principal moments, principal axes as a
        quaternion) of every world of the chunk; the model's derived constants follow, the state is kept."""
        for w, m in self.models.items():
            d = self.datas[w]
            m.body_mass[bodies], m.body_ipos[bodies] = mass[w], ipos[w]
            m.body_inertia[bodies], m.body_iquat[bodies] = inertia[w], iquat[w]
            qpos, qvel = d.qpos.copy(), d.qvel.copy()
            mujoco.mj_setConst(m, d)  # subtree masses and constraint scaling of the new inertias
            d.qpos[:], d.qvel[:] = qpos, qvel
            self._update_kinematics(w)

    def contacts(self) -> int:
        """Active contacts over the chunk's worlds in the last step."""
        return sum(d.ncon for d in self.datas.values())

    def ground_touches(self, ground: int, skip_geoms: set[int], min_force: float) -> list[tuple[int, int]]:
        """(world, MuJoCo body id) of every body of the chunk's worlds that a geom other than ``skip_geoms``
        pressed onto the ground geom ``ground`` with a force above ``min_force`` [N] in the last physics step."""
        hits, wrench = set(), np.zeros(6)
        for w, d in self.datas.items():
            m = self.models[w]
            for i in range(d.ncon):
                c = d.contact[i]
                if ground not in (c.geom1, c.geom2):
                    continue
                other = c.geom2 if c.geom1 == ground else c.geom1
                if other in skip_geoms:
                    continue
                mujoco.mj_contactForce(m, d, i, wrench)
                if np.linalg.norm(wrench[:3]) > min_force:
                    hits.add((w, int(m.geom_bodyid[other])))
        return sorted(hits)

    def touching_pairs(self, bodies_a: Sequence[int], bodies_b: Sequence[int],
                       min_force: float) -> list[tuple[int, int, int]]:
        """(world, position in ``bodies_a``, position in ``bodies_b``) of every body pair of the two lists (MuJoCo
        body ids) that touched with a contact force above ``min_force`` [N] in the last physics step, each once."""
        pos_a = {b: i for i, b in enumerate(bodies_a)}
        pos_b = {b: i for i, b in enumerate(bodies_b)}
        hits, wrench = set(), np.zeros(6)
        for w, d in self.datas.items():
            m = self.models[w]
            for i in range(d.ncon):
                c = d.contact[i]
                b1, b2 = int(m.geom_bodyid[c.geom1]), int(m.geom_bodyid[c.geom2])
                if b1 in pos_a and b2 in pos_b:
                    pair = (w, pos_a[b1], pos_b[b2])
                elif b2 in pos_a and b1 in pos_b:
                    pair = (w, pos_a[b2], pos_b[b1])
                else:
                    continue
                if pair in hits:
                    continue
                mujoco.mj_contactForce(m, d, i, wrench)
                if np.linalg.norm(wrench[:3]) > min_force:
                    hits.add(pair)
        return sorted(hits)


def _serve(conn: Any, chunk: Chunk) -> None:
    """A worker process: run the chunk's methods as the main process asks, until it closes the pipe; each answer
    carries its request's number. Ctrl-C reaches the whole process group; the main process handles it (a
    checkpoint), so the worker ignores it."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    parent = os.getppid()
    while True:
        while not conn.poll(1.0):  # a sibling worker holds this pipe too, so a dead parent is seen by its pid
            if os.getppid() != parent:
                return
        try:
            request, name, args = conn.recv()
        except EOFError:
            return
        if name == "close":
            return
        try:
            conn.send((request, "ok", getattr(chunk, name)(*args)))
        except Exception:  # sent back with its traceback and raised in the main process
            conn.send((request, "error", traceback.format_exc()))


def _close_pipes(pipes: list[Any]) -> None:
    """Ask the workers behind ``pipes`` to exit and close the main process's ends (a forked sibling keeps its own
    copy of each end, so closing alone would not end a worker)."""
    for pipe in pipes:
        try:
            pipe.send((-1, "close", ()))
            pipe.close()
        except (BrokenPipeError, EOFError, OSError):
            pass


_clock = time.monotonic
"""The clock of the workers' deadlines (a test moves it to play a suspension)."""

_SUSPENDED_GAP_S = 5.0
"""A wait between two polls (each at most 0.5 s) longer than this means the main process itself was not running."""


class WorkerFailure(RuntimeError):
    """A worker process died, stopped answering or raised; the message names the worker, its pid and why. The
    worlds cannot be stepped any more: every worker has been stopped."""


def _exit_reason(proc: Any) -> str:
    """How a finished worker process ended: its exit status, or the signal that killed it."""
    code = proc.exitcode
    if code is not None and code < 0:
        try:
            return f"killed by {signal.Signals(-code).name}"
        except ValueError:
            return f"killed by signal {-code}"
    return f"exited with status {code}"


def _process_state(pid: int) -> str:
    """The kernel's word for a process's state (``T (stopped)``, ``R (running)``, ...), where it can be read."""
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                if line.startswith("State:"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return "unknown"


class WorldChunks:
    """Every world of the batch, cut into ``workers`` chunks: in this process for one, else one forked worker process
    per chunk. :meth:`call` runs a :class:`Chunk` method on every chunk and returns their results; a worker that
    dies, raises or does not answer within ``timeout_s`` ends the batch with a :class:`WorkerFailure`."""

    def __init__(self, models: Sequence[mujoco.MjModel], io: ChunkIO, workers: int, timeout_s: float = 30.0) -> None:
        """Build the chunks of ``models`` (one per world) and start the workers."""
        parts = [c for c in np.array_split(np.arange(len(models)), max(1, workers)) if c.size]
        self.workers = len(parts)
        self.timeout_s = timeout_s
        """Seconds a worker may take to answer one call."""
        self._local: Chunk | None = None
        self._pipes: list[Any] = []
        self._procs: list[Any] = []
        self._request = 0
        self._deadline = 0.0
        """When the call in progress gives up on a worker that has not answered (``time.monotonic()``)."""
        self._failure: str | None = None
        self._finalizer = weakref.finalize(self, _close_pipes, [])
        if len(parts) == 1:
            self._local = Chunk(parts[0], models, io)
            return
        ctx = mp.get_context("fork")  # the chunks' models and the shared arrays are inherited, not pickled
        for part in parts:
            parent, child = ctx.Pipe()
            proc = ctx.Process(target=_serve, args=(child, Chunk(part, models, io)), daemon=True)
            proc.start()
            child.close()
            self._pipes.append(parent)
            self._procs.append(proc)
        self._finalizer = weakref.finalize(self, _close_pipes, list(self._pipes))  # also when collected

    @property
    def pids(self) -> tuple[int, ...]:
        """The worker processes' ids (none for one chunk stepped in this process)."""
        return tuple(p.pid for p in self._procs)

    def call(self, name: str, *args: Any) -> list[Any]:
        """Run ``Chunk.<name>(*args)`` on every chunk (the workers at the same time); their results in chunk
        order. Every worker's answer is read before anything is raised, and answers to earlier requests are
        dropped, so no stale answer is left for the next call.

        Raises:
            WorkerFailure: a worker died, did not answer within :attr:`timeout_s`, or raised (its traceback in the
                message); the workers are stopped and every later call raises the same.
        """
        if self._local is not None:
            return [getattr(self._local, name)(*args)]
        if self._failure is not None:
            raise WorkerFailure(f"the MuJoCo workers were stopped after an earlier failure: {self._failure}")
        self._request += 1
        request = self._request
        errors: list[str] = []
        for k, pipe in enumerate(self._pipes):
            try:
                pipe.send((request, name, args))
            except (BrokenPipeError, OSError):
                errors.append(self._dead(k, name))
        if errors:
            self._fail(errors[0])
        results: list[Any] = []
        self._deadline = _clock() + self.timeout_s  # one deadline for all workers, moved by a suspension
        for k, pipe in enumerate(self._pipes):
            answer = self._answer(k, pipe, request, name)
            if isinstance(answer, str):
                errors.append(answer)
                results.append(None)
            else:
                results.append(answer[0])
        if errors:
            self._fail(errors[0] if len(errors) == 1 else "; ".join(errors))
        return results

    def _answer(self, k: int, pipe: Any, request: int, name: str) -> tuple[Any] | str:
        """Worker ``k``'s answer to ``request``: ``(result,)``, or a message saying why there is none. Waits until
        the call's deadline (``_deadline``), which a suspension of this process moves on for every worker."""
        proc = self._procs[k]
        last = _clock()
        while True:
            now = _clock()
            if now - last > _SUSPENDED_GAP_S:  # this process was suspended (Ctrl-Z, a stopped process group):
                self._deadline += now - last  # the time it did not run is no worker's fault
            last = now
            remaining = self._deadline - now
            try:
                ready = pipe.poll(min(max(remaining, 0.0), 0.5))  # past the deadline: an answer already in counts
                if ready:
                    got, status, value = pipe.recv()
            except (EOFError, OSError):
                return self._dead(k, name)
            if not ready:
                if not proc.is_alive():
                    return self._dead(k, name)
                if remaining <= 0.0:
                    return (f"MuJoCo worker {k} (pid {proc.pid}) did not answer {name} within {self.timeout_s:g} s "
                            f"(process state: {_process_state(proc.pid)}; --env.sim.worker-timeout-s sets the "
                            "limit)")
                continue
            if got != request:  # the answer to a call that failed before it was read
                continue
            if status != "ok":
                return f"MuJoCo worker {k} (pid {proc.pid}) failed in {name}:\n{value}"
            return (value,)

    def _dead(self, k: int, name: str) -> str:
        proc = self._procs[k]
        proc.join(timeout=1.0)
        return f"MuJoCo worker {k} (pid {proc.pid}) {_exit_reason(proc)} during {name}"

    def _fail(self, message: str) -> None:
        """Stop every worker and raise :class:`WorkerFailure` with ``message``."""
        self._failure = message
        self._stop_workers()
        raise WorkerFailure(message)

    def _stop_workers(self) -> None:
        self._finalizer()
        for proc in self._procs:
            proc.join(timeout=2)
            if proc.is_alive():  # a stopped (SIGSTOP) or hung worker does not read its pipe
                proc.kill()
                proc.join(timeout=2)

    def close(self) -> None:
        """Stop the worker processes."""
        self._stop_workers()
        self._pipes, self._procs = [], []


__all__ = ["Chunk", "ChunkIO", "WorkerFailure", "WorldChunks", "raw_shapes", "shared_array"]
