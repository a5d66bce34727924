"""The UDP bridge between the robot process and the policy process, its safe stop, and a fault injector.

One exchange per policy step (``docs/deploy.md``):

1. the robot sends OBSERVATION ``k`` (its readings and commands) to the policy's port;
2. the policy process answers with ACTION ``ref_seq = k`` (joint targets) to the address the observation came from;
3. the robot waits for that action until ``action_deadline_s`` (wall time) after sending ``k``. Every datagram read
   meanwhile is checked (:class:`ActionFilter`); rejected ones are counted and never applied. Without a valid
   action by the deadline the robot holds the default pose with the PD (safe stop) for that step and flags the
   next observation ``HELD_DEFAULT``; the first valid action afterwards ends the safe stop.

:class:`FaultySocket` wraps a socket's ``sendto`` to drop, corrupt, truncate, duplicate, delay or reorder chosen
datagrams, so the tests (and ``sim2sim --inject``) can check that the counters match what was injected.

Both sides are built for one robot (a :class:`~legged_manip.robot.RobotDescription`): payload widths, the safe-stop
pose and the observations follow its layouts (:class:`~legged_manip.deploy.protocol.Codec`).
"""

from __future__ import annotations

import itertools
import socket
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from legged_manip.deploy.protocol import (
    HEADER,
    Codec,
    DecodeError,
    Flag,
    LinkStats,
    Message,
    MsgType,
    SequenceFilter,
)
from legged_manip.deploy.runtime import RobotObservation, default_pose_targets
from legged_manip.robot import RobotDescription

DEFAULT_POLICY_PORT = 17001
"""UDP port the policy process listens on by default (``--port``)."""
DEFAULT_ROBOT_PORT = 17002
"""UDP port the robot process binds by default (0 picks a free port; the policy answers to the sender)."""
FAULT_KINDS: tuple[str, ...] = ("drop", "corrupt", "truncate", "duplicate", "delay", "reorder")
"""What :class:`FaultySocket` can do to one datagram (see its docstring)."""


def now_ns() -> int:
    """The monotonic clock [ns] that timestamps messages."""
    return time.monotonic_ns()


@dataclass(kw_only=True, frozen=True)
class BridgeCfg:
    """Addresses and timing of the robot side of the bridge."""

    policy_host: str = "127.0.0.1"
    """Host of the policy process."""
    policy_port: int = DEFAULT_POLICY_PORT
    """UDP port of the policy process."""
    robot_host: str = "127.0.0.1"
    """Address the robot side binds."""
    robot_port: int = DEFAULT_ROBOT_PORT
    """UDP port the robot side binds (0: any free port)."""
    action_deadline_s: float = 0.02
    """Wall time after sending an observation within which its action must arrive, else safe stop [s]."""
    drain_s: float = 0.05
    """On close, datagrams still arriving within this time are read and counted [s]."""

    def __post_init__(self) -> None:
        """Validate every field."""
        for name in ("policy_port", "robot_port"):
            port = getattr(self, name)
            if not 0 <= port <= 65535:
                raise ValueError(f"BridgeCfg.{name}: {port} is outside [0, 65535]")
        if self.policy_port == 0:
            raise ValueError("BridgeCfg.policy_port: 0 is not a port the robot can send to (1-65535)")
        if not 0.0 < self.action_deadline_s <= 10.0:
            raise ValueError(f"BridgeCfg.action_deadline_s: {self.action_deadline_s} is outside (0, 10] s")
        if not 0.0 <= self.drain_s <= 10.0:
            raise ValueError(f"BridgeCfg.drain_s: {self.drain_s} is outside [0, 10] s")


class ActionFilter:
    """The robot side's checks of one datagram: decoding, type, sequence, and the observation it answers."""

    def __init__(self, robot: RobotDescription) -> None:
        """Counters at zero, no sequence seen; messages are decoded with ``robot``'s payload widths."""
        self.codec = Codec(robot)
        self.stats = LinkStats()
        self.sequence = SequenceFilter()

    def accept(self, data: bytes, awaited: int) -> Message | None:
        """The action in ``data`` if it is valid and answers observation ``awaited``; else ``None`` (counted).

        A decodable action is rejected as ``duplicate`` or ``out_of_order`` by its own ``seq``, as ``stale`` when it
        answers an older observation than ``awaited``, and as ``bad_ref`` when it answers one not sent yet. An
        action with an old ``seq`` that answers ``awaited`` comes from a restarted policy process: the sequence
        check starts over (counted in ``stats.restarts``) and the action is accepted.
        """
        self.stats.received += 1
        try:
            msg = self.codec.decode(data)
        except DecodeError as err:
            self.stats.reject(err.reason)
            return None
        if msg.msg_type != MsgType.ACTION:
            self.stats.reject("bad_type")
            return None
        reason = self.sequence.check(msg.seq)
        if reason is not None and msg.ref_seq == awaited:
            # An old seq answering the observation just sent: no earlier action can, so the policy restarted
            self.sequence.restart()
            self.stats.restarts += 1
            reason = self.sequence.check(msg.seq)
        if reason is None and msg.ref_seq != awaited:
            reason = "stale" if msg.ref_seq < awaited else "bad_ref"
        if reason is not None:
            self.stats.reject(reason)
            return None
        self.stats.accepted += 1
        return msg


@dataclass
class SafeStopEvent:
    """A run of consecutive steps without a valid action, during which the robot held the default pose."""

    start_step: int
    """Robot step at which it began."""
    steps: int = 0
    """Steps it lasted (still counting while ``RobotBridge.in_safe_stop``)."""


@dataclass
class BridgeStep:
    """What one exchange gave the robot."""

    targets: np.ndarray
    """(num_actuated,) = (18,) joint targets to apply [rad]: the policy's, or the default pose in safe stop."""
    from_policy: bool
    """True when ``targets`` is a valid action for this step's observation."""
    obs_seq: int
    """``seq`` of this step's observation (the ``ref_seq`` of the action applied)."""
    action_seq: int | None
    """``seq`` of the applied action, ``None`` in safe stop."""
    round_trip_s: float | None
    """Wall time from sending the observation to receiving its action [s], ``None`` in safe stop."""


class RobotBridge:
    """The robot side: sends observations, waits for their actions, falls back to the safe stop."""

    def __init__(self, cfg: BridgeCfg, robot: RobotDescription, sock: Any | None = None,
                 log: Callable[[str], None] | None = None) -> None:
        """Bind the robot's UDP socket (or use ``sock``, e.g. a :class:`FaultySocket`); ``log`` gets event lines.

        ``robot`` gives the payload widths and the safe-stop pose (its default pose).
        """
        self.cfg = cfg
        self.robot = robot
        self.codec = Codec(robot)
        if sock is None:
            sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            sock.bind((cfg.robot_host, cfg.robot_port))
        self.sock = sock
        self.policy_addr = (cfg.policy_host, cfg.policy_port)
        self.filter = ActionFilter(robot)
        self.log = log or (lambda line: None)
        self.safe_targets = default_pose_targets(robot)
        self.seq = 0
        """``seq`` of the last observation sent."""
        self.step_count = 0
        """Exchanges done."""
        self.deadline_missed = 0
        """Steps without a valid action by the deadline (each one held the default pose)."""
        self.in_safe_stop = False
        self.events: list[SafeStopEvent] = []
        """Safe-stop events, oldest first."""
        self.round_trips: list[float] = []
        """Round-trip times of the applied actions [s]."""
        self.send_errors = 0
        """Observations the OS refused to send (e.g. no policy process listening yet)."""
        self._held_default = False

    @property
    def address(self) -> tuple[str, int]:
        """The bound ``(host, port)`` of the robot side."""
        return self.sock.getsockname()

    def exchange(self, obs: RobotObservation | np.ndarray, episode_start: bool = False) -> BridgeStep:
        """Send this step's observation and return the targets to apply (the policy's, or the safe stop's)."""
        payload = obs.to_array() if isinstance(obs, RobotObservation) else np.asarray(obs, dtype=np.float32)
        flags = Flag.NONE
        if episode_start:
            flags |= Flag.EPISODE_START
        if self._held_default:
            flags |= Flag.HELD_DEFAULT
        self.seq += 1
        sent = time.monotonic()
        self._send(self.codec.encode(Message(MsgType.OBSERVATION, self.seq, 0, now_ns(), payload, flags)))
        msg = self._wait(self.seq, sent + self.cfg.action_deadline_s)
        step = self.step_count
        self.step_count += 1
        if msg is None:
            self.deadline_missed += 1
            if not self.in_safe_stop:
                self.in_safe_stop = True
                self.events.append(SafeStopEvent(start_step=step))
                self.log(f"safe stop at step {step}: no valid action for observation {self.seq} within "
                         f"{1000 * self.cfg.action_deadline_s:.0f} ms; holding the default pose")
            self.events[-1].steps += 1
            self._held_default = True
            return BridgeStep(self.safe_targets.copy(), False, self.seq, None, None)
        if self.in_safe_stop:
            self.in_safe_stop = False
            self.log(f"resumed at step {step} after {self.events[-1].steps} safe-stop step(s)")
        self._held_default = False
        round_trip = time.monotonic() - sent
        self.round_trips.append(round_trip)
        return BridgeStep(msg.payload.copy(), True, self.seq, msg.seq, round_trip)

    def _wait(self, awaited: int, deadline: float) -> Message | None:
        """Read datagrams until a valid action for ``awaited`` or the ``deadline`` (monotonic seconds)."""
        while True:
            remaining = deadline - time.monotonic()
            if remaining <= 0.0:
                return None
            self.sock.settimeout(remaining)
            try:
                data, _ = self.sock.recvfrom(self.codec.recv_bytes)
            except TimeoutError:
                return None
            except ConnectionRefusedError:  # an earlier datagram found no policy process listening
                continue
            msg = self.filter.accept(data, awaited)
            if msg is not None:
                return msg

    def _send(self, data: bytes) -> None:
        """Send to the policy process; a refused or failed send only loses the datagram (the deadline handles it)."""
        try:
            self.sock.sendto(data, self.policy_addr)
        except OSError as err:
            self.send_errors += 1
            if self.send_errors == 1:
                self.log(f"send to {self.policy_addr} failed: {err}")

    def close(self, shutdown_policy: bool = True) -> None:
        """Tell the policy process to exit (unless not asked), count late datagrams, close the socket."""
        if shutdown_policy:
            self.seq += 1
            self._send(self.codec.encode(Message(MsgType.SHUTDOWN, self.seq, 0, now_ns(), np.zeros(0, np.float32))))
        if self.cfg.drain_s > 0.0:
            self._wait(awaited=self.seq + 1, deadline=time.monotonic() + self.cfg.drain_s)
        self.sock.close()

    def summary(self) -> dict[str, Any]:
        """Counters and timings of the robot side."""
        trips = np.asarray(self.round_trips) * 1000.0
        return {
            "steps": self.step_count, "actions_applied": len(self.round_trips),
            "deadline_missed": self.deadline_missed, "send_errors": self.send_errors,
            "safe_stop_events": [(e.start_step, e.steps) for e in self.events],
            "round_trip_ms_mean": float(trips.mean()) if trips.size else None,
            "round_trip_ms_p99": float(np.percentile(trips, 99)) if trips.size else None,
            "received": self.filter.stats.as_dict(),
        }


class PolicyServer:
    """The policy side: answers each accepted observation with the controller's joint targets.

    ``controller(obs, episode_start, held_default) -> targets (num_actuated,)``, e.g. :meth:`PolicyRuntime.step`.
    When several observations are waiting, only the newest accepted one is answered and the older ones count as
    ``stale``.
    """

    def __init__(self, controller: Callable[[RobotObservation, bool, bool], np.ndarray], robot: RobotDescription,
                 sock: Any) -> None:
        """Serve ``robot``'s observations on the bound ``sock`` (a UDP socket or a :class:`FaultySocket`)."""
        self.controller = controller
        self.robot = robot
        self.codec = Codec(robot)
        self.sock = sock
        self.stats = LinkStats()
        self.sequence = SequenceFilter()
        self.seq = 0
        """``seq`` of the last action sent."""
        self.sent: dict[int, np.ndarray] = {}
        """Targets sent, by the ``seq`` of the observation they answer."""
        self.compute_s: list[float] = []
        """Controller time per answered observation [s]."""
        self.send_errors = 0
        """Actions the OS refused to send."""
        self.shutdown = False

    def handle(self, data: bytes) -> Message | None:
        """Check one datagram; the accepted observation (or ``None``). A SHUTDOWN sets :attr:`shutdown`.

        Observation ``seq`` 1 flagged ``EPISODE_START`` after later ones is a restarted robot process: the sequence
        check starts over (counted in ``stats.restarts``).
        """
        self.stats.received += 1
        try:
            msg = self.codec.decode(data)
        except DecodeError as err:
            self.stats.reject(err.reason)
            return None
        if msg.msg_type == MsgType.ACTION:
            self.stats.reject("bad_type")
            return None
        reason = self.sequence.check(msg.seq)
        if reason is not None and msg.seq == 1 and msg.flags & Flag.EPISODE_START:
            # A robot process counts from 1 and flags its first observation: the robot restarted
            self.sequence.restart()
            self.stats.restarts += 1
            reason = self.sequence.check(msg.seq)
        if reason is not None:
            self.stats.reject(reason)
            return None
        self.stats.accepted += 1
        if msg.msg_type == MsgType.SHUTDOWN:
            self.shutdown = True
            return None
        return msg

    def answer(self, msg: Message, addr: tuple[str, int]) -> np.ndarray:
        """Run the controller on observation ``msg`` and send its targets to ``addr``."""
        start = time.perf_counter()
        targets = self.controller(RobotObservation.from_array(msg.payload, self.robot),
                                  bool(msg.flags & Flag.EPISODE_START), bool(msg.flags & Flag.HELD_DEFAULT))
        targets = np.asarray(targets, dtype=np.float32)
        self.compute_s.append(time.perf_counter() - start)
        self.seq += 1
        try:
            self.sock.sendto(self.codec.encode(Message(MsgType.ACTION, self.seq, msg.seq, now_ns(), targets)), addr)
        except OSError:  # the robot process is gone; it will time out and hold its default pose
            self.send_errors += 1
        self.sent[msg.seq] = targets
        return targets

    def serve(self, idle_timeout_s: float = 30.0) -> None:
        """Answer observations until a SHUTDOWN arrives or nothing arrives for ``idle_timeout_s``."""
        while not self.shutdown:
            self.sock.settimeout(idle_timeout_s)
            try:
                first = self.sock.recvfrom(self.codec.recv_bytes)
            except TimeoutError:
                return
            except ConnectionRefusedError:  # an earlier action found no robot listening
                continue
            batch = [first]
            self.sock.setblocking(False)
            try:
                while True:
                    batch.append(self.sock.recvfrom(self.codec.recv_bytes))
            except (BlockingIOError, ConnectionRefusedError):
                pass
            newest: tuple[Message, tuple[str, int]] | None = None
            for data, addr in batch:
                msg = self.handle(data)
                if msg is None:
                    continue
                if newest is not None:
                    self.stats.reject("stale")
                    self.stats.accepted -= 1
                newest = (msg, addr)
            if newest is not None and not self.shutdown:
                self.answer(*newest)

    def summary(self) -> dict[str, Any]:
        """Counters and controller timings of the policy side."""
        compute = np.asarray(self.compute_s) * 1000.0
        return {
            "actions_sent": self.seq, "send_errors": self.send_errors, "received": self.stats.as_dict(),
            "compute_ms_mean": float(compute.mean()) if compute.size else None,
            "compute_ms_p99": float(np.percentile(compute, 99)) if compute.size else None,
            "injected": dict(getattr(self.sock, "injected", {})),
        }


def parse_faults(spec: str) -> dict[int, str]:
    """``"12:drop,30:corrupt"`` -> ``{12: "drop", 30: "corrupt"}`` (datagram number, 1-based: fault).

    Raises:
        ValueError: naming the bad entry, the allowed kinds, and neighbouring numbers (faults must be >= 2 apart).
    """
    faults: dict[int, str] = {}
    for entry in filter(None, (part.strip() for part in spec.split(","))):
        number, sep, kind = entry.partition(":")
        if not sep or not number.strip().isdigit() or int(number) < 1:
            raise ValueError(f"fault {entry!r}: expected <datagram number >= 1>:<kind>")
        if kind.strip() not in FAULT_KINDS:
            raise ValueError(f"fault {entry!r}: kind {kind.strip()!r} is not one of {list(FAULT_KINDS)}")
        faults[int(number)] = kind.strip()
    numbers = sorted(faults)
    for a, b in itertools.pairwise(numbers):
        if b - a < 2:
            raise ValueError(f"faults at datagrams {a} and {b}: faults must be at least 2 datagrams apart")
    return faults


@dataclass
class FaultySocket:
    """A socket whose ``sendto`` damages chosen datagrams (counted by their number, 1-based); the rest is passed on.

    - ``drop``: not sent;
    - ``corrupt``: the first payload byte (or, without payload, a CRC byte) is inverted, so the CRC fails;
    - ``truncate``: only the first half of the datagram is sent;
    - ``duplicate``: sent twice;
    - ``delay``: held back and sent just before the next datagram (one message period late);
    - ``reorder``: held back and sent just after the next datagram (the two arrive swapped).
    """

    sock: Any
    faults: Mapping[int, str]
    sent: int = 0
    """Datagrams handed to :meth:`sendto`."""
    injected: dict[str, int] = field(default_factory=lambda: dict.fromkeys(FAULT_KINDS, 0))
    """Faults applied, by kind."""
    _before: list[tuple[bytes, Any]] = field(default_factory=list)
    _after: list[tuple[bytes, Any]] = field(default_factory=list)

    def sendto(self, data: bytes, addr: Any) -> int:
        """Send ``data`` to ``addr`` with this datagram's fault, flushing held datagrams around it."""
        self.sent += 1
        fault = self.faults.get(self.sent)
        now: list[bytes] = [data]
        if fault is not None:
            self.injected[fault] += 1
            if fault == "drop":
                now = []
            elif fault == "corrupt":
                i = HEADER.size if len(data) > HEADER.size + 4 else len(data) - 1
                now = [data[:i] + bytes([data[i] ^ 0xFF]) + data[i + 1:]]
            elif fault == "truncate":
                now = [data[: len(data) // 2]]
            elif fault == "duplicate":
                now = [data, data]
        before, after = self._before, self._after
        self._before, self._after = [], []
        if fault == "delay":
            self._before.append((data, addr))
            now = []
        elif fault == "reorder":
            self._after.append((data, addr))
            now = []
        for held, held_addr in before:
            self.sock.sendto(held, held_addr)
        for datagram in now:
            self.sock.sendto(datagram, addr)
        for held, held_addr in after:
            self.sock.sendto(held, held_addr)
        return len(data)

    def __getattr__(self, name: str) -> Any:
        """Everything else (``recvfrom``, ``settimeout``, ``close``, ...) is the wrapped socket's."""
        return getattr(self.sock, name)
