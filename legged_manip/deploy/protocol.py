"""The bridge's binary messages: a fixed little-endian header, a float32 payload and a CRC32 trailer.

Layout (``docs/deploy.md`` has the table)::

    offset size field
         0    4 magic          b"LMWB"
         4    1 version        PROTOCOL_VERSION
         5    1 msg_type       MsgType (1 observation, 2 action, 3 shutdown)
         6    2 flags          Flag bits (episode start, default pose held)
         8    4 seq            sender's message counter, +1 per message, starts at 1
        12    4 ref_seq        action: seq of the observation it answers; else 0
        16    8 timestamp_ns   sender's monotonic clock [ns] when the message was built
        24    4 payload_len    bytes of payload (4 x number of float32 values)
        28    n payload        float32 values, little-endian
      28+n    4 crc32          zlib.crc32 of bytes [0, 28 + n)

:func:`decode` never trusts a field before checking it and raises :class:`DecodeError` with a ``reason`` that the
receivers count (``REJECT_REASONS``). The payload width of each message type is the robot's
(:func:`payload_widths`, from :func:`~legged_manip.deploy.layout.deploy_layouts`); a :class:`Codec` built for one
robot encodes and decodes its messages.
"""

from __future__ import annotations

import enum
import struct
import zlib
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np

from legged_manip.deploy.layout import deploy_layouts
from legged_manip.robot import RobotDescription

MAGIC = b"LMWB"
"""First four bytes of every message (legged-manip whole-body)."""
PROTOCOL_VERSION = 1
"""Bumped whenever the header or a payload layout changes meaning."""
HEADER = struct.Struct("<4sBBHIIQI")
"""magic, version, msg_type, flags, seq, ref_seq, timestamp_ns, payload_len (28 bytes)."""
CRC = struct.Struct("<I")
"""The CRC32 trailer (4 bytes)."""
MAX_DATAGRAM = 1024
"""Smallest receive buffer [bytes]; a :class:`Codec` uses at least this and at least twice its robot's largest
message (an observation of the Go1 + WidowX is 248 bytes), so an over-long datagram is seen whole and rejected."""
U32_MAX = 2**32 - 1


class MsgType(enum.IntEnum):
    """Message types and who sends them."""

    OBSERVATION = 1
    """Robot -> policy: one step's sensor readings and commands (``DeployLayouts.robot_obs``)."""
    ACTION = 2
    """Policy -> robot: joint targets answering one observation (``DeployLayouts.action``)."""
    SHUTDOWN = 3
    """Robot -> policy: the run is over (empty payload); the policy process exits."""


def payload_widths(robot: RobotDescription) -> Mapping[MsgType, int]:
    """Number of float32 payload values of each message type for ``robot`` (read-only; 54, 18 and 0 for the Go1 +
    WidowX)."""
    layouts = deploy_layouts(robot)
    return MappingProxyType({MsgType.OBSERVATION: layouts.robot_obs.dim, MsgType.ACTION: layouts.action.dim,
                             MsgType.SHUTDOWN: 0})


class Flag(enum.IntFlag):
    """Bits of the ``flags`` field."""

    NONE = 0
    EPISODE_START = 1
    """Observation: the robot was (re)set; the policy clears its history and last action."""
    HELD_DEFAULT = 2
    """Observation: the previous step held the default pose (safe stop), not the policy's action."""


REJECT_REASONS: tuple[str, ...] = (
    "truncated", "bad_magic", "bad_version", "bad_length", "bad_crc", "bad_type", "bad_payload", "bad_ref",
    "duplicate", "out_of_order", "stale",
)
"""Why a received datagram is rejected; every receiver counts each reason separately."""


class DecodeError(ValueError):
    """A datagram that is not a valid message; ``reason`` is one of ``REJECT_REASONS``."""

    def __init__(self, reason: str, detail: str) -> None:
        """Store the reason (a counter key) and a human-readable detail."""
        if reason not in REJECT_REASONS:
            raise ValueError(f"reason: {reason!r} is not one of {list(REJECT_REASONS)}")
        super().__init__(f"{reason}: {detail}")
        self.reason = reason


@dataclass(frozen=True)
class Message:
    """One decoded message."""

    msg_type: MsgType
    seq: int
    """Sender's message counter."""
    ref_seq: int
    """For an action, the ``seq`` of the observation it answers; else 0."""
    timestamp_ns: int
    """Sender's monotonic clock when the message was built [ns]."""
    payload: np.ndarray
    """float32 values, (payload_width[msg_type],) for the robot in use (:func:`payload_widths`)."""
    flags: Flag = Flag.NONE


def encode(msg: Message, payload_width: Mapping[MsgType, int]) -> bytes:
    """The datagram of ``msg``, whose payload must have ``payload_width[msg.msg_type]`` values
    (:func:`payload_widths` of the robot in use; :meth:`Codec.encode` passes its own).

    Raises:
        ValueError: naming the field that is out of range (sequence numbers, payload width).
    """
    msg_type = MsgType(msg.msg_type)
    for name in ("seq", "ref_seq"):
        value = getattr(msg, name)
        if not 0 <= value <= U32_MAX:
            raise ValueError(f"Message.{name}: {value} is outside [0, {U32_MAX}]")
    if not 0 <= msg.timestamp_ns < 2**64:
        raise ValueError(f"Message.timestamp_ns: {msg.timestamp_ns} is outside [0, 2**64)")
    payload = np.ascontiguousarray(msg.payload, dtype="<f4").reshape(-1)
    if payload.size != payload_width[msg_type]:
        raise ValueError(f"Message.payload: {payload.size} values, a {msg_type.name} carries "
                         f"{payload_width[msg_type]}")
    body = HEADER.pack(MAGIC, PROTOCOL_VERSION, int(msg_type), int(msg.flags), msg.seq, msg.ref_seq,
                       msg.timestamp_ns, payload.nbytes) + payload.tobytes()
    return body + CRC.pack(zlib.crc32(body))


def decode(data: bytes, payload_width: Mapping[MsgType, int]) -> Message:
    """The message in datagram ``data``, payload widths checked against ``payload_width`` (:func:`payload_widths` of
    the robot in use; :meth:`Codec.decode` passes its own).

    Checks, in order: length of the header, magic, version, declared payload length against the datagram
    length, CRC32, message type, payload width for that type, finite payload.

    Raises:
        DecodeError: with the first failing check as its ``reason``.
    """
    if len(data) < HEADER.size + CRC.size:
        raise DecodeError("truncated", f"{len(data)} bytes, a message has at least {HEADER.size + CRC.size}")
    magic, version, msg_type, flags, seq, ref_seq, stamp, payload_len = HEADER.unpack_from(data)
    if magic != MAGIC:
        raise DecodeError("bad_magic", f"magic {magic!r}, expected {MAGIC!r}")
    if version != PROTOCOL_VERSION:
        raise DecodeError("bad_version", f"version {version}, this side speaks {PROTOCOL_VERSION}")
    expected = HEADER.size + payload_len + CRC.size
    if len(data) < expected:
        raise DecodeError("truncated", f"{len(data)} bytes, the header declares {expected}")
    if len(data) > expected or payload_len % 4:
        raise DecodeError("bad_length", f"{len(data)} bytes with a declared payload of {payload_len} bytes")
    (crc,) = CRC.unpack_from(data, HEADER.size + payload_len)
    if crc != zlib.crc32(data[: HEADER.size + payload_len]):
        raise DecodeError("bad_crc", "CRC32 mismatch")
    try:
        kind = MsgType(msg_type)
    except ValueError:
        raise DecodeError("bad_type", f"message type {msg_type}, known: {[int(t) for t in MsgType]}") from None
    width = payload_len // 4
    if width != payload_width[kind]:
        raise DecodeError("bad_payload", f"{width} values, a {kind.name} carries {payload_width[kind]}")
    payload = np.frombuffer(data, dtype="<f4", count=width, offset=HEADER.size).astype(np.float32)
    if not np.isfinite(payload).all():
        raise DecodeError("bad_payload", "non-finite payload value")
    return Message(msg_type=kind, seq=seq, ref_seq=ref_seq, timestamp_ns=stamp, payload=payload,
                   flags=Flag(flags & int(Flag.EPISODE_START | Flag.HELD_DEFAULT)))


class Codec:
    """The messages of one robot: :func:`encode` and :func:`decode` with that robot's payload widths."""

    def __init__(self, robot: RobotDescription) -> None:
        """Take the payload widths from ``robot``'s deploy layouts and size the receive buffer for them."""
        self.robot = robot
        """The robot whose layouts the payloads follow."""
        self.payload_width: Mapping[MsgType, int] = payload_widths(robot)
        """float32 values per message type."""
        largest = HEADER.size + 4 * max(self.payload_width.values()) + CRC.size
        self.recv_bytes: int = max(MAX_DATAGRAM, 2 * largest)
        """Receive buffer size [bytes]: at least twice the largest valid message (and ``MAX_DATAGRAM``)."""

    def message_bytes(self, msg_type: MsgType) -> int:
        """Length of a datagram of type ``msg_type`` [bytes]: header, payload and CRC."""
        return HEADER.size + 4 * self.payload_width[MsgType(msg_type)] + CRC.size

    def encode(self, msg: Message) -> bytes:
        """The datagram of ``msg`` (see :func:`encode`)."""
        return encode(msg, self.payload_width)

    def decode(self, data: bytes) -> Message:
        """The message in datagram ``data`` (see :func:`decode`)."""
        return decode(data, self.payload_width)


class SequenceFilter:
    """Rejects duplicated and out-of-order messages of one sender, by their ``seq``.

    A message whose ``seq`` was accepted before is a duplicate; one older than the newest accepted (and not seen)
    arrived out of order. Everything else is new and becomes the newest.
    """

    def __init__(self, window: int = 256) -> None:
        """Remember the last ``window`` accepted sequence numbers (for the duplicate check)."""
        if window < 1:
            raise ValueError(f"window: {window} must be >= 1")
        self.window = window
        self.newest: int | None = None
        """The highest accepted ``seq`` so far."""
        self._seen: dict[int, None] = {}

    def restart(self) -> None:
        """Forget every number seen (the sender restarted and counts from 1 again)."""
        self.newest = None
        self._seen.clear()

    def check(self, seq: int) -> str | None:
        """``None`` and remember ``seq`` when it is new; else the reject reason (``duplicate``, ``out_of_order``)."""
        if seq in self._seen:
            return "duplicate"
        if self.newest is not None and seq < self.newest:
            return "out_of_order"
        self.newest = seq
        self._seen[seq] = None
        if len(self._seen) > self.window:
            del self._seen[next(iter(self._seen))]
        return None


class LinkStats:
    """Counters of one receiving side: datagrams received and accepted, and rejects by reason."""

    def __init__(self) -> None:
        """All counters at zero."""
        self.received = 0
        self.accepted = 0
        self.restarts = 0
        """Times the sender was found restarted (its sequence numbers started over)."""
        self.rejected: dict[str, int] = dict.fromkeys(REJECT_REASONS, 0)

    def reject(self, reason: str) -> None:
        """Count one rejected datagram."""
        self.rejected[reason] += 1

    @property
    def total_rejected(self) -> int:
        """Sum over every reason."""
        return sum(self.rejected.values())

    def as_dict(self) -> dict[str, int]:
        """The counters as one flat dict (reasons with a zero count included)."""
        return {"received": self.received, "accepted": self.accepted, "restarts": self.restarts, **self.rejected}
