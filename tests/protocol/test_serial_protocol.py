"""The serial-bridge protocol: codec, PROTOCOL.md and firmware, held to each other.

Expected bytes are literals worked out by hand from PROTOCOL.md (and checked against an
independent bitwise CRC below), never computed by the code under test. The firmware's
portable C is compiled for this machine and compared with the Python codec.
"""

from __future__ import annotations

import itertools
import random
import re
import shutil
import subprocess
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from prctl.boards.serial.protocol import (
    MAX_PAYLOAD,
    PROTOCOL_VERSION,
    SYNC,
    CrcFailure,
    DecoderStats,
    DeviceSession,
    ErrorCode,
    ErrorReply,
    ExchangeReply,
    ExchangeRequest,
    Frame,
    FrameDecoder,
    HelloReply,
    HelloRequest,
    HostSession,
    Incoming,
    MsgType,
    Reply,
    Request,
    SetWatchdogReply,
    SetWatchdogRequest,
    Status,
    ZeroReply,
    ZeroRequest,
    code_to_volts,
    crc16,
    decode_reply,
    decode_request,
    elapsed_us,
    encode_frame,
    encode_reply,
    encode_request,
    volts_to_code,
)
from prctl.errors import BoardError, BoardOpenError, BoardTimeoutError
from tests.protocol.serial_examples import (
    AVR_HELLO,
    DOC,
    EXAMPLES,
    FIRMWARE,
    ex,
    ref_crc,
    ref_frame,
)

# ---------------------------------------------------------------------------------
# CRC


def test_crc_known_answer() -> None:
    assert crc16(b"123456789") == 0x29B1
    assert ref_crc(b"123456789") == 0x29B1


@given(st.binary(max_size=300))
def test_crc_matches_bitwise_reference(data: bytes) -> None:
    assert crc16(data) == ref_crc(data)


def test_example_crcs_are_the_reference_crc() -> None:
    for name, text in EXAMPLES.items():
        if name == "resync-stream":
            continue
        frame = bytes.fromhex(text)
        assert ref_crc(frame[2:-2]) == int.from_bytes(frame[-2:], "big"), name


# ---------------------------------------------------------------------------------
# The document


def doc_examples() -> dict[str, str]:
    text = DOC.read_text(encoding="utf-8")
    found: dict[str, str] = {}
    pattern = r"^# example: ([\w-]+)\n((?:[0-9A-F]{2}(?: [0-9A-F]{2})*\n)+)"
    for name, block in re.findall(pattern, text, flags=re.MULTILINE):
        assert name not in found, f"example {name} appears twice in PROTOCOL.md"
        found[name] = " ".join(block.split())
    return found


def test_document_examples_are_exactly_these() -> None:
    assert doc_examples() == EXAMPLES


def test_document_states_the_crc_check_value() -> None:
    assert "0x29B1" in DOC.read_text(encoding="utf-8")


# ---------------------------------------------------------------------------------
# Exact bytes


def test_hello_bytes() -> None:
    assert encode_request(0, HelloRequest()) == ex("hello-request")
    assert encode_reply(0, AVR_HELLO) == ex("hello-reply")
    assert decode_reply(only_frame(ex("hello-reply"))) == AVR_HELLO
    assert decode_request(only_frame(ex("hello-request"))) == HelloRequest()


def test_exchange_bytes() -> None:
    request = ExchangeRequest((2048, 3071))
    assert encode_request(1, request) == ex("exchange-request")
    assert AVR_HELLO.ao_codes((0.0, 2.5)) == (2048, 3071)
    reply = ExchangeReply((512, 634, 512, 430), 1_234_567, Status(0))
    assert encode_reply(1, reply) == ex("exchange-reply")
    frame = only_frame(ex("exchange-reply"))
    assert (frame.seq, frame.msg_type) == (1, 0x82)
    assert decode_reply(frame) == reply
    assert decode_request(only_frame(ex("exchange-request"))) == request


def test_zero_bytes() -> None:
    assert encode_request(2, ZeroRequest()) == ex("zero-request")
    assert encode_reply(2, ZeroReply(Status(0))) == ex("zero-reply")
    assert decode_reply(only_frame(ex("zero-reply"))) == ZeroReply(Status(0))


def test_watchdog_tripped_bytes() -> None:
    assert encode_request(3, ExchangeRequest((3071, 1024))) == ex("exchange-3-request")
    assert encode_request(4, ExchangeRequest((3071, 1024))) == ex("exchange-watchdog-request")
    tripped = ExchangeReply((512, 652, 512, 433), 1_400_250, Status.WATCHDOG_TRIPPED)
    assert encode_reply(4, tripped) == ex("exchange-watchdog-reply")
    reply = decode_reply(only_frame(ex("exchange-watchdog-reply")))
    assert isinstance(reply, ExchangeReply)
    assert reply.status == Status.WATCHDOG_TRIPPED
    assert reply.timestamp_us == 1_400_250
    quiet = ExchangeReply((512, 640, 512, 431), 1_300_250)
    assert encode_reply(3, quiet) == ex("exchange-3-reply")
    quiet.raise_for_status()
    with pytest.raises(BoardError, match="watchdog"):
        reply.raise_for_status()
    with pytest.raises(BoardError, match="clamped"):
        ExchangeReply((0, 0, 0, 0), 0, Status.OUTPUT_CLAMPED).raise_for_status()
    ExchangeReply((0, 0, 0, 0), 0, Status.RX_DISCARDED | Status(0x80)).raise_for_status()


def test_error_bytes() -> None:
    with pytest.raises(BoardError) as refused:
        SetWatchdogRequest(0)
    assert refused.value.code == ErrorCode.BAD_VALUE
    raw = encode_frame(5, MsgType.SET_WATCHDOG, b"\x00\x00")
    assert raw == ex("set-watchdog-0-request")
    [item] = DeviceSession().feed(raw)
    assert item == Incoming(5, ErrorReply(ErrorCode.BAD_VALUE, MsgType.SET_WATCHDOG))
    assert not item.accepted
    assert isinstance(item.message, ErrorReply)
    assert encode_reply(item.seq, item.message) == ex("set-watchdog-0-reply")
    assert decode_reply(only_frame(ex("set-watchdog-0-reply"))) == ErrorReply(4, 4)


def test_set_watchdog_bytes() -> None:
    assert encode_request(6, SetWatchdogRequest(100)) == ex("set-watchdog-request")
    assert encode_reply(6, SetWatchdogReply(100)) == ex("set-watchdog-reply")


def test_resync_example() -> None:
    decoder = FrameDecoder()
    assert decoder.feed(ex("resync-stream")) == [Frame(0, 1, b"")]
    assert decoder.stats == DecoderStats(frames=1, discarded_bytes=5, bad_crc=0, bad_length=1)
    assert decoder.pending == 0


def only_frame(data: bytes) -> Frame:
    decoder = FrameDecoder()
    [frame] = decoder.feed(data)
    assert decoder.pending == 0
    return frame


# ---------------------------------------------------------------------------------
# The decoder on damaged streams

HELLO = bytes.fromhex(EXAMPLES["hello-request"])
EXCHANGE = bytes.fromhex(EXAMPLES["exchange-request"])


def test_corrupted_crc_is_dropped_and_counted() -> None:
    bad = bytearray(EXCHANGE)
    bad[6] ^= 0x10
    decoder = FrameDecoder()
    events = decoder.feed_events(bytes(bad) + HELLO)
    assert events == [CrcFailure(1, 2), Frame(0, 1, b"")]
    stats = decoder.stats
    assert (stats.frames, stats.bad_crc, stats.discarded_bytes) == (1, 1, len(bad))


def test_corrupted_crc_byte() -> None:
    bad = EXCHANGE[:-1] + bytes((EXCHANGE[-1] ^ 0x01,))
    decoder = FrameDecoder()
    assert decoder.feed(bad) == []
    assert decoder.stats.bad_crc == 1


def test_dropped_byte_loses_only_that_frame() -> None:
    damaged = EXCHANGE[:5] + EXCHANGE[6:]
    decoder = FrameDecoder()
    # The damaged frame borrows the next frame's first byte to make up its length,
    # fails its CRC, and the rescan finds the HELLO intact.
    assert decoder.feed(damaged + HELLO) == [Frame(0, 1, b"")]
    assert decoder.stats.bad_crc == 1
    assert decoder.stats.discarded_bytes == len(damaged)


def test_garbage_before_a_frame() -> None:
    garbage = bytes([0x00, 0xFF, 0x5A, 0xA5, 0x13, 0xA5])
    decoder = FrameDecoder()
    assert decoder.feed(garbage + EXCHANGE) == [Frame(1, 2, bytes.fromhex("0008FF0B"))]
    assert decoder.stats.discarded_bytes == len(garbage)


def test_frame_split_across_many_feeds() -> None:
    decoder = FrameDecoder()
    stream = b"\x42" + EXCHANGE + HELLO
    got: list[Frame] = []
    for k in range(len(stream)):
        got += decoder.feed(stream[k : k + 1])
        if k < len(EXCHANGE):
            assert got == [], "a frame was delivered before its last byte"
    assert got == [Frame(1, 2, bytes.fromhex("0008FF0B")), Frame(0, 1, b"")]
    assert decoder.pending == 0


def test_oversize_length_is_rejected_without_waiting() -> None:
    decoder = FrameDecoder()
    oversize = b"\xa5\x5a" + bytes((MAX_PAYLOAD + 1,))
    assert decoder.feed(oversize) == []
    # Rejected at once: nothing is held back waiting for 72 bytes.
    assert decoder.pending == 0
    assert decoder.stats.bad_length == 1
    assert decoder.feed(HELLO) == [Frame(0, 1, b"")]


def test_frame_hidden_behind_a_false_sync_is_found_on_stall() -> None:
    decoder = FrameDecoder()
    false_sync = b"\xa5\x5a\x3c"  # promises 60 payload bytes that never come
    assert decoder.feed(false_sync + HELLO) == []
    assert decoder.pending == len(false_sync) + len(HELLO)
    assert decoder.flush() == [Frame(0, 1, b"")]
    assert decoder.pending == 0
    assert decoder.stats.discarded_bytes == len(false_sync)


def test_frame_hidden_behind_a_false_sync_is_found_when_bytes_continue() -> None:
    decoder = FrameDecoder()
    stream = b"\xa5\x5a\x08" + HELLO + EXCHANGE
    assert decoder.feed(stream) == [Frame(0, 1, b""), Frame(1, 2, bytes.fromhex("0008FF0B"))]


def test_partial_frame_waits_then_stall_discards_it() -> None:
    decoder = FrameDecoder()
    assert decoder.feed(EXCHANGE[:7]) == []
    assert decoder.pending == 7
    assert decoder.flush() == []
    assert decoder.pending == 0
    assert decoder.stats.discarded_bytes == 7


def test_lone_first_sync_byte_is_held() -> None:
    decoder = FrameDecoder()
    assert decoder.feed(b"\x00\xa5") == []
    assert decoder.pending == 1
    assert decoder.feed(HELLO[1:]) == [Frame(0, 1, b"")]


def test_reset_discards_held_bytes() -> None:
    decoder = FrameDecoder()
    decoder.feed(EXCHANGE[:4])
    decoder.reset()
    assert decoder.pending == 0
    assert decoder.stats.discarded_bytes == 4
    assert decoder.feed(EXCHANGE[4:]) == []


def test_smaller_payload_bound() -> None:
    decoder = FrameDecoder(max_payload=2)
    assert decoder.feed(EXCHANGE + HELLO) == [Frame(0, 1, b"")]
    assert decoder.stats.bad_length == 1


def test_encode_frame_refuses_out_of_range_fields() -> None:
    with pytest.raises(BoardError):
        encode_frame(256, 1)
    with pytest.raises(BoardError):
        encode_frame(0, -1)
    with pytest.raises(BoardError) as too_long:
        encode_frame(0, 1, bytes(MAX_PAYLOAD + 1))
    assert too_long.value.code == ErrorCode.BAD_LENGTH
    assert len(encode_frame(0, 1, bytes(MAX_PAYLOAD))) == MAX_PAYLOAD + 7


# ---------------------------------------------------------------------------------
# Messages and scaling


def test_volts_to_code() -> None:
    assert volts_to_code(0.0) == 2048
    assert volts_to_code(-5.0) == 0
    assert volts_to_code(5.0) == 4095
    assert volts_to_code(2.5) == 3071
    assert volts_to_code(-2.5) == 1024
    assert volts_to_code(9.0) == 4095
    assert volts_to_code(-1e308) == 0
    assert volts_to_code(1e308) == 4095
    assert volts_to_code(0.0, bits=10) == 512
    # Exact ties round up, not to even as Python's round() would.
    assert volts_to_code(0.5, bits=3, lo_v=0.0, hi_v=7.0) == 1
    assert volts_to_code(2.5, bits=3, lo_v=0.0, hi_v=7.0) == 3
    for bad in (float("nan"), float("inf")):
        with pytest.raises(BoardError):
            volts_to_code(bad)


def test_code_to_volts() -> None:
    assert code_to_volts(0) == -5.0
    assert code_to_volts(4095) == 5.0
    assert code_to_volts(2048) == pytest.approx(10 / 4095 / 2, abs=1e-12)
    with pytest.raises(BoardError):
        code_to_volts(4096)


@given(st.integers(0, 4095))
def test_codes_survive_volts(code: int) -> None:
    assert volts_to_code(code_to_volts(code)) == code


def test_hello_scaling_uses_the_reported_resolution() -> None:
    volts = AVR_HELLO.ai_volts((0, 512, 1023, 430))
    assert volts[0] == -5.12
    assert volts[2] == 5.12
    assert volts[1] == pytest.approx(0.005, abs=1e-3)
    assert volts[3] == pytest.approx(-0.816, abs=1e-3)
    assert AVR_HELLO.ao_zero_code == 2048
    with pytest.raises(BoardError):
        AVR_HELLO.ai_volts((0, 0, 1024, 0))  # a 10-bit device cannot send 1024
    with pytest.raises(BoardError):
        AVR_HELLO.ai_volts((0, 0, 0))
    with pytest.raises(BoardError):
        AVR_HELLO.ao_codes((0.0,))


def test_require() -> None:
    AVR_HELLO.require(ai_channels=4, ao_channels=2)
    with pytest.raises(BoardOpenError, match="needs 4"):
        AVR_HELLO.require(ai_channels=4, ao_channels=3)
    future = HelloReply(**{**AVR_HELLO.__dict__, "version": PROTOCOL_VERSION + 1})
    with pytest.raises(BoardOpenError, match="version"):
        future.require(ai_channels=4, ao_channels=2)


def test_message_validation() -> None:
    with pytest.raises(BoardError):
        HelloReply(**{**AVR_HELLO.__dict__, "device_id": "x" * 33})
    with pytest.raises(BoardError):
        HelloReply(**{**AVR_HELLO.__dict__, "device_id": "bad\nid"})
    with pytest.raises(BoardError):
        HelloReply(**{**AVR_HELLO.__dict__, "ai_range_mv": (5000, -5000)})
    with pytest.raises(BoardError):
        ExchangeRequest((70000, 0))
    with pytest.raises(BoardError):
        ExchangeRequest((True, 0))
    with pytest.raises(BoardError):
        ExchangeRequest(())
    with pytest.raises(BoardError):
        SetWatchdogRequest(1001)
    assert ExchangeRequest([1, 2]).ao_codes == (1, 2)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("msg_type", "payload", "code"),
    [
        (MsgType.HELLO, b"\x00", ErrorCode.BAD_LENGTH),
        (MsgType.EXCHANGE, b"\x00\x08\xff", ErrorCode.BAD_LENGTH),
        (MsgType.EXCHANGE, b"", ErrorCode.BAD_LENGTH),
        (MsgType.ZERO, b"\x01", ErrorCode.BAD_LENGTH),
        (MsgType.SET_WATCHDOG, b"\x32", ErrorCode.BAD_LENGTH),
        (MsgType.SET_WATCHDOG, b"\xe9\x03", ErrorCode.BAD_VALUE),
        (0x05, b"", ErrorCode.UNKNOWN_TYPE),
        (MsgType.EXCHANGE_REPLY, b"", ErrorCode.UNKNOWN_TYPE),
    ],
)
def test_decode_request_refusals(msg_type: int, payload: bytes, code: ErrorCode) -> None:
    with pytest.raises(BoardError) as refused:
        decode_request(Frame(9, msg_type, payload))
    assert refused.value.code == code
    [item] = DeviceSession().feed(encode_frame(9, msg_type, payload))
    assert item == Incoming(9, ErrorReply(code, msg_type))


@pytest.mark.parametrize(
    ("msg_type", "payload"),
    [
        (MsgType.HELLO_REPLY, bytes(14)),
        (MsgType.EXCHANGE_REPLY, bytes(6)),
        (MsgType.EXCHANGE_REPLY, bytes(14)),
        (MsgType.ZERO_REPLY, b""),
        (MsgType.SET_WATCHDOG_REPLY, b"\x00\x00"),
        (MsgType.ERROR, b"\x01"),
        (MsgType.HELLO, b""),
    ],
)
def test_decode_reply_refusals(msg_type: int, payload: bytes) -> None:
    with pytest.raises(BoardError):
        decode_reply(Frame(0, msg_type, payload))


def test_elapsed_us_wraps() -> None:
    assert elapsed_us(0xFFFF_FF00, 0x0000_0100) == 0x200
    assert elapsed_us(10, 25) == 15


ai_codes = st.lists(st.integers(0, 0xFFFF), min_size=1, max_size=16).map(tuple)
ao_codes = st.lists(st.integers(0, 0xFFFF), min_size=1, max_size=8).map(tuple)
statuses = st.integers(0, 255).map(Status)
hellos = st.builds(
    HelloReply,
    version=st.integers(0, 255),
    ai_channels=st.integers(1, 16),
    ao_channels=st.integers(1, 8),
    ai_bits=st.integers(1, 16),
    ao_bits=st.integers(1, 16),
    ai_range_mv=st.tuples(st.integers(-32768, -1), st.integers(0, 32767)),
    ao_range_mv=st.tuples(st.integers(-32768, 0), st.integers(1, 32767)),
    watchdog_ms=st.integers(1, 0xFFFF),
    device_id=st.text(st.characters(min_codepoint=0x20, max_codepoint=0x7E), max_size=32),
)
replies = st.one_of(
    hellos,
    st.builds(ExchangeReply, ai_codes, st.integers(0, 0xFFFF_FFFF), statuses),
    st.builds(ZeroReply, statuses),
    st.builds(SetWatchdogReply, st.integers(1, 1000)),
    st.builds(ErrorReply, st.integers(0, 255), st.integers(0, 255)),
)
requests = st.one_of(
    st.just(HelloRequest()),
    st.builds(ExchangeRequest, ao_codes),
    st.just(ZeroRequest()),
    st.builds(SetWatchdogRequest, st.integers(1, 1000)),
)


@given(st.integers(0, 255), replies)
def test_reply_round_trip(seq: int, reply: Reply) -> None:
    frame = only_frame(encode_reply(seq, reply))
    assert frame.seq == seq
    assert decode_reply(frame) == reply


@given(st.integers(0, 255), requests)
def test_request_round_trip(seq: int, request: Request[Any]) -> None:
    wire = encode_request(seq, request)
    assert wire == ref_frame(seq, request.TYPE, request.payload())
    frame = only_frame(wire)
    assert frame.seq == seq
    assert decode_request(frame) == request


# ---------------------------------------------------------------------------------
# Property tests on streams


def chunked(data: bytes, cuts: list[int]) -> Iterator[bytes]:
    edges = sorted({0, len(data), *(c % (len(data) + 1) for c in cuts)})
    for a, b in itertools.pairwise(edges):
        yield data[a:b]


frames_st = st.builds(
    Frame,
    st.integers(0, 255),
    st.integers(0, 255),
    st.binary(max_size=MAX_PAYLOAD),
)


@given(frames_st, st.lists(st.integers(0, 200), max_size=8))
def test_frame_round_trip(frame: Frame, cuts: list[int]) -> None:
    wire = frame.encode()
    assert wire == ref_frame(frame.seq, frame.msg_type, frame.payload)
    decoder = FrameDecoder()
    got: list[Frame] = []
    for chunk in chunked(wire, cuts):
        got += decoder.feed(chunk)
    assert got == [frame]
    assert decoder.pending == 0
    assert decoder.stats.discarded_bytes == 0


def _sync_heavy_bytes() -> st.SearchStrategy[bytes]:
    """Garbage that keeps the resynchroniser busy: sync bytes, false headers, damage."""
    noise = st.binary(max_size=12)
    syncs = st.lists(st.sampled_from([0xA5, 0x5A, 0x00, 0xFF]), max_size=6).map(bytes)
    false_header = st.builds(
        lambda n, rest: SYNC + bytes((n,)) + rest,
        st.integers(0, 255),
        st.binary(max_size=12),
    )
    damaged = st.builds(
        lambda f, k, bit: _flip(f.encode(), k, bit), frames_st, st.integers(0), st.integers(0, 7)
    )
    truncated = st.builds(lambda f, k: _drop(f.encode(), k), frames_st, st.integers(0))
    return st.lists(st.one_of(noise, syncs, false_header, damaged, truncated), max_size=4).map(
        b"".join
    )


def _flip(wire: bytes, k: int, bit: int) -> bytes:
    k %= len(wire) - 2  # damage after the sync, so it is not a different garbage case
    out = bytearray(wire)
    out[2 + k] ^= 1 << bit
    return bytes(out)


def _drop(wire: bytes, k: int) -> bytes:
    k %= len(wire)
    return wire[:k] + wire[k + 1 :]


def _could_start_frame(stream: bytes, p: int) -> bool:
    """Whether an independent check finds a CRC-valid frame starting at p."""
    if stream[p : p + 2] != SYNC or p + 3 > len(stream):
        return False
    n = stream[p + 2]
    end = p + 7 + n
    if n > MAX_PAYLOAD or end > len(stream):
        return False
    return ref_crc(stream[p + 2 : end - 2]) == int.from_bytes(stream[end - 2 : end], "big")


@settings(max_examples=300)
@given(
    st.lists(st.tuples(_sync_heavy_bytes(), frames_st), max_size=6),
    _sync_heavy_bytes(),
    st.lists(st.integers(0, 10_000), max_size=12),
)
def test_garbage_between_frames_never_fakes_or_loses_a_frame(
    pairs: list[tuple[bytes, Frame]], tail: bytes, cuts: list[int]
) -> None:
    stream = b""
    starts: set[int] = set()
    for garbage, frame in pairs:
        stream += garbage
        starts.add(len(stream))
        stream += frame.encode()
    stream += tail
    # A stretch of garbage that is itself a valid frame (by chance, 1 in 65536 a
    # candidate) is a real frame, not a decoder fault: leave such cases out.
    assume(not any(_could_start_frame(stream, p) for p in range(len(stream)) if p not in starts))

    decoder = FrameDecoder()
    got: list[Frame] = []
    for chunk in chunked(stream, cuts):
        got += decoder.feed(chunk)
    got += decoder.flush()
    assert got == [frame for _, frame in pairs]
    assert decoder.pending == 0
    stats = decoder.stats
    assert stats.frames == len(pairs)
    assert stats.discarded_bytes == len(stream) - sum(len(f.encode()) for _, f in pairs)


@given(st.binary(max_size=200), st.lists(st.integers(0, 10_000), max_size=10))
def test_chunking_never_changes_the_result(stream: bytes, cuts: list[int]) -> None:
    whole = FrameDecoder()
    expected = whole.feed_events(stream) + whole.flush_events()
    pieces = FrameDecoder()
    got: list[Frame | CrcFailure] = []
    for chunk in chunked(stream, cuts):
        got += pieces.feed_events(chunk)
    got += pieces.flush_events()
    assert got == expected
    assert pieces.stats == whole.stats


# ---------------------------------------------------------------------------------
# Host side


def reply_bytes(seq: int, reply: ExchangeReply | ErrorReply | ZeroReply) -> bytes:
    return encode_reply(seq, reply)


def test_host_session_round_trip() -> None:
    session = HostSession()
    hello = session.start(HelloRequest())
    assert hello.wire == ex("hello-request")
    assert hello.feed(ex("hello-reply")[:10]) is None
    info = hello.feed(ex("hello-reply")[10:])
    assert info == AVR_HELLO
    assert session.outstanding is None

    exchange = session.start(ExchangeRequest(info.ao_codes((0.0, 2.5))))
    assert exchange.wire == ex("exchange-request")
    reply = exchange.feed(ex("exchange-reply"))
    assert reply is not None
    assert reply.ai_codes == (512, 634, 512, 430)
    assert info.ai_volts(reply.ai_codes)[1] == pytest.approx(1.226, abs=1e-3)

    zero = session.start(ZeroRequest())
    assert zero.wire == ex("zero-request")
    assert zero.feed(ex("zero-reply")) == ZeroReply(Status(0))


def test_host_wrong_sequence_is_an_error() -> None:
    session = HostSession(first_seq=7)
    pending = session.start(ExchangeRequest((2048, 2048)))
    stale = reply_bytes(6, ExchangeReply((0, 0, 0, 0), 0))
    with pytest.raises(BoardError, match="sequence 6"):
        pending.feed(stale)
    assert session.outstanding is None
    assert session.next_seq == 8
    with pytest.raises(BoardError, match="no longer outstanding"):
        pending.feed(b"")


def test_recovery_request_drops_late_replies_to_its_own_earlier_requests() -> None:
    session = HostSession(first_seq=5)
    zero = session.start(ZeroRequest(), skip_late=True)
    late = reply_bytes(4, ExchangeReply((0, 0, 0, 0), 0)) + reply_bytes(255, ZeroReply())
    assert zero.feed(late) is None  # 1 and 6 behind: replies the fault abandoned
    assert zero.feed(reply_bytes(5, ZeroReply())) == ZeroReply()


def test_recovery_request_still_fails_on_a_frame_from_beyond_its_window() -> None:
    session = HostSession(first_seq=20)
    zero = session.start(ZeroRequest(), skip_late=True)
    with pytest.raises(BoardError, match="sequence 21"):  # ahead: nobody asked for it
        zero.feed(reply_bytes(21, ZeroReply()))
    zero = session.start(ZeroRequest(), skip_late=True)
    with pytest.raises(BoardError, match="sequence 2 "):  # 19 behind: too old to be ours
        zero.feed(reply_bytes(2, ZeroReply()))


def test_host_error_reply_raises_with_its_code() -> None:
    session = HostSession(first_seq=5)
    pending = session.start(SetWatchdogRequest(100))
    with pytest.raises(BoardError) as refused:
        pending.feed(ex("set-watchdog-0-reply"))
    assert refused.value.code == ErrorCode.BAD_VALUE
    assert "BAD_VALUE" in str(refused.value)


def test_host_wrong_reply_type_is_an_error() -> None:
    session = HostSession(first_seq=2)
    pending = session.start(ExchangeRequest((2048, 2048)))
    with pytest.raises(BoardError, match="answered with ZERO_REPLY"):
        pending.feed(ex("zero-reply"))


def test_host_timeout() -> None:
    session = HostSession()
    pending = session.start(HelloRequest())
    assert pending.feed(b"\x00\x13") is None
    err = pending.timed_out(0.005)
    assert isinstance(err, BoardTimeoutError)
    assert isinstance(err, BoardError)
    assert "5.0 ms" in str(err)
    assert "2 bytes discarded" in str(err)
    assert session.outstanding is None
    late = session.start(HelloRequest())
    with pytest.raises(BoardError, match="sequence 0"):
        late.feed(ex("hello-reply"))


def test_host_one_request_at_a_time() -> None:
    session = HostSession()
    session.start(HelloRequest())
    with pytest.raises(BoardError, match="outstanding"):
        session.start(ZeroRequest())


def test_host_extra_frame_fails_the_next_request() -> None:
    session = HostSession(first_seq=2)
    zero = session.start(ZeroRequest())
    assert zero.feed(ex("zero-reply") + ex("zero-reply")) == ZeroReply()
    after = session.start(ZeroRequest())
    with pytest.raises(BoardError, match="sequence 2"):
        after.feed(b"")


def test_host_sequence_wraps() -> None:
    session = HostSession(first_seq=255)
    assert session.start(ZeroRequest()).seq == 255
    session.resync()
    assert session.start(ZeroRequest()).seq == 0


def test_host_stall_recovers_a_hidden_reply() -> None:
    session = HostSession(first_seq=2)
    pending = session.start(ZeroRequest())
    assert pending.feed(b"\xa5\x5a\x30" + ex("zero-reply")) is None
    assert pending.stall() == ZeroReply()


# ---------------------------------------------------------------------------------
# Device side


def test_device_reports_bad_crc_once_per_burst() -> None:
    device = DeviceSession()
    bad = bytearray(EXCHANGE)
    bad[5] ^= 0x01
    items = device.feed(bytes(bad) * 3)
    assert items == [Incoming(1, ErrorReply(ErrorCode.BAD_CRC, MsgType.EXCHANGE))]
    assert device.take_rx_discarded()
    assert not device.take_rx_discarded()
    items = device.feed(HELLO + bytes(bad))
    assert items == [
        Incoming(0, HelloRequest()),
        Incoming(1, ErrorReply(ErrorCode.BAD_CRC, MsgType.EXCHANGE)),
    ]
    assert items[0].accepted


def test_device_checks_its_output_count() -> None:
    device = DeviceSession(ao_channels=2)
    [item] = device.feed(encode_request(3, ExchangeRequest((1, 2, 3))))
    assert item == Incoming(3, ErrorReply(ErrorCode.BAD_LENGTH, MsgType.EXCHANGE))
    [item] = device.feed(encode_request(4, ExchangeRequest((1, 2))))
    assert item == Incoming(4, ExchangeRequest((1, 2)))


def test_device_stall() -> None:
    device = DeviceSession()
    assert device.feed(b"\xa5\x5a\x3c" + HELLO) == []
    assert device.stall() == [Incoming(0, HelloRequest())]


# ---------------------------------------------------------------------------------
# The firmware, compiled for this machine


@pytest.fixture(scope="module")
def host_test(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """`make host-test`: builds protocol.c and device.c with cc and runs the self-test.

    Fails rather than skips without a compiler: this is the only check that the
    firmware and the codec agree.
    """
    for tool in ("make", "cc"):
        if shutil.which(tool) is None:
            pytest.fail(f"{tool} is not installed; it is needed to check the firmware")
    out = tmp_path_factory.mktemp("host-test")
    run = subprocess.run(
        ["make", "-C", str(FIRMWARE), "--no-print-directory", "host-test", f"HOST_BUILD={out}"],
        capture_output=True,
        text=True,
        check=False,
        timeout=300,
    )
    if run.returncode != 0:
        pytest.fail(f"make host-test failed:\n{run.stdout}\n{run.stderr}")
    assert "selftest: ok" in run.stdout
    return out / "host_test"


def run_host(binary: Path, mode: str, lines: list[str] | None = None) -> list[str]:
    run = subprocess.run(
        [str(binary), mode],
        input="".join(f"{line}\n" for line in lines or []),
        capture_output=True,
        text=True,
        check=False,
        timeout=120,
    )
    assert run.returncode == 0, run.stderr
    return run.stdout.splitlines()


def hexs(data: bytes) -> str:
    return data.hex(" ").upper()


def test_firmware_transcript_matches_the_document(host_test: Path) -> None:
    lines = run_host(host_test, "transcript")
    frames = dict(line.split(" ", 1) for line in lines if not line.startswith(("dac ", "hidden")))
    documented = {k: v for k, v in EXAMPLES.items() if k != "resync-stream"}
    assert {k: v for k, v in frames.items() if k in documented} == documented
    dacs = [tuple(int(x) for x in line.split()[1:]) for line in lines if line.startswith("dac ")]
    assert dacs == [
        (0, 2048, 2048),  # reset: 0 V before anything else
        (1234, 2048, 3071),
        (1244, 2048, 2048),  # ZERO
        (1300, 3071, 1024),
        (1351, 2048, 2048),  # watchdog: more than 50 ms after 1300, not at 1350
        (1400, 3071, 1024),
        (1430, 4095, 0),  # clamped
        (1443, 2048, 2048),  # the EXCHANGE found after the inter-byte timeout
    ]


def test_firmware_clamps_and_recovers_hidden_frames(host_test: Path) -> None:
    lines = dict(line.split(" ", 1) for line in run_host(host_test, "transcript"))
    clamp = decode_reply(only_frame(bytes.fromhex(lines["exchange-clamp-reply"])))
    assert isinstance(clamp, ExchangeReply)
    assert clamp.status == Status.OUTPUT_CLAMPED
    assert lines["hidden-immediate"].strip() == ""
    ms, reply_hex = lines["hidden-reply"].split(" ", 1)
    assert ms == "1443"  # more than 2 ms of silence after 1440
    hidden = decode_reply(only_frame(bytes.fromhex(reply_hex)))
    assert isinstance(hidden, ExchangeReply)
    assert hidden.status == Status.RX_DISCARDED
    assert hidden.ai_codes == (1023, 652, 0, 433)


def test_firmware_crc_matches(host_test: Path) -> None:
    rng = random.Random(20240601)
    data = [b"", b"123456789"] + [rng.randbytes(rng.randrange(1, 80)) for _ in range(200)]
    got = run_host(host_test, "crc", [d.hex() for d in data])
    assert got[1] == "29B1"
    assert got == [f"{crc16(d):04X}" for d in data]


def test_firmware_encoding_matches(host_test: Path) -> None:
    rng = random.Random(7)
    cases = [
        (rng.randrange(256), rng.randrange(256), rng.randbytes(rng.randrange(MAX_PAYLOAD + 1)))
        for _ in range(200)
    ]
    got = run_host(host_test, "encode", [f"{s:02x} {t:02x} {p.hex()}" for s, t, p in cases])
    assert got == [hexs(encode_frame(s, t, p)) for s, t, p in cases]
    assert run_host(host_test, "encode", [f"00 01 {bytes(MAX_PAYLOAD + 1).hex()}"]) == ["too-long"]


def random_stream(rng: random.Random) -> bytes:
    parts: list[bytes] = []
    for _ in range(rng.randrange(8)):
        frame = encode_frame(
            rng.randrange(256), rng.randrange(256), rng.randbytes(rng.randrange(12))
        )
        kind = rng.randrange(6)
        if kind == 0:
            parts.append(frame)
        elif kind == 1:
            parts.append(_flip(frame, rng.randrange(100), rng.randrange(8)))
        elif kind == 2:
            parts.append(_drop(frame, rng.randrange(100)))
        elif kind == 3:
            parts.append(SYNC + bytes((rng.randrange(256),)))
        elif kind == 4:
            parts.append(bytes(rng.choice([0xA5, 0x5A, 0x00]) for _ in range(rng.randrange(5))))
        else:
            parts.append(rng.randbytes(rng.randrange(10)))
    return b"".join(parts)


def python_decode_line(stream: bytes) -> str:
    decoder = FrameDecoder()
    events: list[Frame | CrcFailure] = []
    for k in range(len(stream)):
        events += decoder.feed_events(stream[k : k + 1])
    events += decoder.flush_events()
    tokens = [
        f"F:{e.seq:02X}:{e.msg_type:02X}:{e.payload.hex().upper()}"
        if isinstance(e, Frame)
        else f"C:{e.seq:02X}:{e.msg_type:02X}"
        for e in events
    ]
    s = decoder.stats
    tokens.append(f"S:{s.frames}:{s.discarded_bytes}:{s.bad_crc}:{s.bad_length}")
    return " ".join(tokens)


def test_firmware_decoder_matches(host_test: Path) -> None:
    rng = random.Random(99)
    streams = [ex("resync-stream"), b"\xa5\x5a\x3c" + HELLO, b"\xa5"]
    streams += [random_stream(rng) for _ in range(400)]
    got = run_host(host_test, "decode", [s.hex() for s in streams])
    assert got[0] == "F:00:01: S:1:5:0:1"
    assert got == [python_decode_line(s) for s in streams]


def random_request(rng: random.Random, seq: int) -> bytes:
    kind = rng.randrange(10)
    if kind == 0:
        return encode_request(seq, HelloRequest())
    if kind == 1:
        return encode_frame(seq, MsgType.HELLO, rng.randbytes(rng.randrange(1, 3)))
    if kind in (2, 3):
        return encode_request(seq, ExchangeRequest((rng.randrange(65536), rng.randrange(65536))))
    if kind == 4:
        return encode_frame(
            seq, MsgType.EXCHANGE, rng.randbytes(rng.choice([0, 1, 2, 3, 5, 6, 20]))
        )
    if kind == 5:
        return encode_frame(seq, MsgType.ZERO, rng.randbytes(rng.choice([0, 0, 1])))
    if kind == 6:
        value = rng.choice([0, 1, 50, 1000, 1001, 65535, rng.randrange(65536)])
        return encode_frame(seq, MsgType.SET_WATCHDOG, value.to_bytes(2, "little"))
    if kind == 7:
        return encode_frame(seq, MsgType.SET_WATCHDOG, rng.randbytes(rng.choice([1, 3])))
    if kind == 8:
        return encode_frame(seq, rng.choice([0x00, 0x05, 0x7F, 0x81, 0x82, 0xFF]), b"")
    frame = encode_request(seq, ZeroRequest())
    return _flip(frame, rng.randrange(100), rng.randrange(8))


def test_firmware_device_agrees_with_device_session(host_test: Path) -> None:
    rng = random.Random(4242)
    chunks: list[bytes] = []
    for seq in range(300):
        chunk = random_request(rng, seq % 256)
        if rng.random() < 0.2:
            chunk = rng.randbytes(rng.randrange(4)) + chunk
        chunks.append(chunk)
    # One chunk a millisecond keeps the device's inter-byte timeout out of it until
    # the final quiet 10 ms, which DeviceSession.stall stands for.
    lines = [f"{t + 1} {c.hex()}" for t, c in enumerate(chunks)]
    lines.append(f"{len(chunks) + 10} ")
    got = run_host(host_test, "device", lines)
    assert len(got) == len(lines)

    device = DeviceSession()
    expected = [device.feed(c) for c in chunks] + [device.stall()]
    for out, want in zip(got, expected, strict=True):
        sent = [] if out == "-" else FrameDecoder().feed(bytes.fromhex(out))
        assert len(sent) == len(want), (out, want)
        for frame, item in zip(sent, want, strict=True):
            assert frame.seq == item.seq
            if isinstance(item.message, ErrorReply):
                assert frame.encode() == encode_reply(item.seq, item.message)
            else:
                assert frame.msg_type == item.message.TYPE | 0x80
                decode_reply(frame)
    assert sum(1 for items in expected for i in items if not i.accepted) > 50
