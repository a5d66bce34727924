"""The bridge's message codec and the receivers' checks, on synthetic datagrams (no sockets, no simulator)."""

from __future__ import annotations

import struct
import zlib

import numpy as np
import pytest

from legged_manip.deploy.bridge import ActionFilter
from legged_manip.deploy.layout import deploy_layouts
from legged_manip.deploy.protocol import (
    CRC,
    HEADER,
    MAGIC,
    PROTOCOL_VERSION,
    Codec,
    DecodeError,
    Flag,
    Message,
    MsgType,
    SequenceFilter,
    decode,
    encode,
    payload_widths,
)
from legged_manip.robot import DEFAULT_ROBOT, get_robot

ROBOT = get_robot(DEFAULT_ROBOT)
CODEC = Codec(ROBOT)
ROBOT_OBS_LAYOUT = deploy_layouts(ROBOT).robot_obs
ACTION_LAYOUT = deploy_layouts(ROBOT).action


def action(seq: int, ref: int, value: float = 0.5) -> bytes:
    """An encoded ACTION answering observation ``ref``."""
    return CODEC.encode(Message(MsgType.ACTION, seq, ref, 123, np.full(ACTION_LAYOUT.dim, value, np.float32)))


def reseal(body: bytes) -> bytes:
    """``body`` (header + payload) with a correct CRC32 appended."""
    return body + CRC.pack(zlib.crc32(body))


def test_round_trip_keeps_every_field() -> None:
    """An observation decodes to what was encoded: header fields, flags and the float32 payload bit for bit."""
    payload = np.linspace(-3.0, 3.0, ROBOT_OBS_LAYOUT.dim, dtype=np.float32)
    msg = Message(MsgType.OBSERVATION, 7, 0, 2**40 + 5, payload, Flag.EPISODE_START | Flag.HELD_DEFAULT)
    data = CODEC.encode(msg)
    # 28-byte header + 54 x 4 payload bytes + 4 CRC bytes
    assert len(data) == 28 + 4 * 54 + 4 == HEADER.size + 4 * ROBOT_OBS_LAYOUT.dim + CRC.size
    assert len(data) == CODEC.message_bytes(MsgType.OBSERVATION) and CODEC.recv_bytes >= 2 * len(data)
    assert data[:4] == MAGIC and data[4] == PROTOCOL_VERSION and data[5] == 1
    assert encode(msg, payload_widths(ROBOT)) == data  # the codec is the module functions with the robot's widths
    out = CODEC.decode(data)
    assert (out.msg_type, out.seq, out.ref_seq, out.timestamp_ns) == (MsgType.OBSERVATION, 7, 0, 2**40 + 5)
    assert out.flags == Flag.EPISODE_START | Flag.HELD_DEFAULT
    np.testing.assert_array_equal(out.payload, payload)
    assert CODEC.decode(action(3, 2)).payload.shape == (18,)
    assert dict(payload_widths(ROBOT)) == {MsgType.OBSERVATION: 54, MsgType.ACTION: 18, MsgType.SHUTDOWN: 0}


def test_encode_names_the_bad_field() -> None:
    """Out-of-range sequence numbers and a payload of the wrong width are refused with the field's name."""
    with pytest.raises(ValueError, match=r"Message.seq: -1 is outside \[0, 4294967295\]"):
        CODEC.encode(Message(MsgType.ACTION, -1, 0, 0, np.zeros(18, np.float32)))
    with pytest.raises(ValueError, match=r"Message\.ref_seq"):
        CODEC.encode(Message(MsgType.ACTION, 1, 2**32, 0, np.zeros(18, np.float32)))
    with pytest.raises(ValueError, match=r"Message\.payload: 17 values, a ACTION carries 18"):
        CODEC.encode(Message(MsgType.ACTION, 1, 0, 0, np.zeros(17, np.float32)))


@pytest.mark.parametrize(
    ("damage", "reason"),
    [
        (lambda d: d[:10], "truncated"),  # shorter than a header
        (lambda d: d[:-5], "truncated"),  # header intact, payload cut
        (lambda d: b"XXXX" + d[4:], "bad_magic"),
        (lambda d: d[:4] + bytes([PROTOCOL_VERSION + 1]) + d[5:], "bad_version"),
        (lambda d: d + b"\x00", "bad_length"),  # longer than declared
        (lambda d: d[:40] + bytes([d[40] ^ 0x01]) + d[41:], "bad_crc"),  # one payload bit flipped
        (lambda d: d[:-1] + bytes([d[-1] ^ 0x80]), "bad_crc"),  # CRC itself damaged
        (lambda d: reseal(d[:5] + bytes([9]) + d[6:-4]), "bad_type"),  # unknown type, valid CRC
        (lambda d: reseal(d[:-4 - 8] + struct.pack("<f", float("nan")) * 2), "bad_payload"),  # NaN, valid CRC
    ],
)
def test_decode_rejects_damaged_datagrams_with_their_reason(damage: object, reason: str) -> None:
    """Each kind of damage is caught by its own check."""
    data = damage(action(1, 1))  # type: ignore[operator]
    with pytest.raises(DecodeError) as info:
        CODEC.decode(data)
    assert info.value.reason == reason


def test_payload_width_is_checked_per_type() -> None:
    """A well-formed message whose payload width is not its type's is refused (an observation typed as action)."""
    body = CODEC.encode(Message(MsgType.OBSERVATION, 1, 0, 0, np.zeros(ROBOT_OBS_LAYOUT.dim, np.float32)))[:-4]
    data = reseal(body[:5] + bytes([int(MsgType.ACTION)]) + body[6:])
    with pytest.raises(DecodeError, match="54 values, a ACTION carries 18") as info:
        CODEC.decode(data)
    assert info.value.reason == "bad_payload"
    with pytest.raises(DecodeError, match="54 values, a ACTION carries 18"):
        decode(data, payload_widths(ROBOT))


def test_sequence_filter_rejects_duplicates_and_late_arrivals() -> None:
    """New numbers pass (gaps allowed); a repeated one is a duplicate; an unseen older one is out of order."""
    f = SequenceFilter(window=4)
    assert [f.check(s) for s in (1, 2, 5)] == [None, None, None]
    assert f.check(5) == "duplicate"
    assert f.check(2) == "duplicate"
    assert f.check(3) == "out_of_order"  # skipped earlier, arrives after 5
    assert f.newest == 5 and f.check(6) is None
    with pytest.raises(ValueError, match="window: 0 must be >= 1"):
        SequenceFilter(window=0)


def test_action_filter_accepts_only_the_answer_to_the_awaited_observation() -> None:
    """Stale answers, answers to unsent observations, wrong types, duplicates and late arrivals are counted."""
    f = ActionFilter(ROBOT)
    assert f.accept(action(1, 1), awaited=1) is not None
    assert f.accept(action(1, 1), awaited=2) is None  # the same datagram again
    assert f.accept(action(2, 1), awaited=2) is None  # answers observation 1 while 2 is awaited
    assert f.accept(action(4, 3), awaited=2) is None  # answers an observation not sent yet
    assert f.accept(action(3, 1), awaited=2) is None  # seq 3 < newest 4: out of order
    obs = CODEC.encode(Message(MsgType.OBSERVATION, 9, 0, 0, np.zeros(ROBOT_OBS_LAYOUT.dim, np.float32)))
    assert f.accept(obs, awaited=2) is None
    assert f.accept(b"\x00" * 3, awaited=2) is None
    good = f.accept(action(5, 2, value=0.25), awaited=2)
    assert good is not None and good.ref_seq == 2 and float(good.payload[0]) == 0.25
    counts = f.stats.as_dict()
    assert counts == {"received": 8, "accepted": 2, "restarts": 0, "truncated": 1, "bad_magic": 0,
                      "bad_version": 0, "bad_length": 0, "bad_crc": 0, "bad_type": 1, "bad_payload": 0,
                      "bad_ref": 1, "duplicate": 1, "out_of_order": 1, "stale": 1}
    assert f.stats.total_rejected == 6


def test_a_restarted_policy_is_recognised_by_answering_the_awaited_observation() -> None:
    """seq starting over is accepted only for an answer to the observation just sent; old answers stay stale."""
    f = ActionFilter(ROBOT)
    for k in range(1, 6):
        assert f.accept(action(k, k), awaited=k) is not None
    assert f.accept(action(1, 5), awaited=7) is None  # old seq, old observation: rejected
    assert f.stats.rejected["duplicate"] == 1 and f.stats.restarts == 0
    assert f.accept(action(1, 7), awaited=7) is not None  # new process, counting from 1 again
    assert f.stats.restarts == 1 and f.sequence.newest == 1
    assert f.accept(action(2, 8), awaited=8) is not None
