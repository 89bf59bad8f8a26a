"""The serial-bridge messages: PROTOCOL.md's worked examples, byte for byte, and validation.

The document's examples are extracted from PROTOCOL.md itself, so the text, these
literals and the codec cannot drift apart.
"""

from __future__ import annotations

import re
from typing import Any

import pytest
from hypothesis import given
from hypothesis import strategies as st

from prctl.boards.serial.protocol import (
    PROTOCOL_VERSION,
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
    decode_reply,
    decode_request,
    elapsed_us,
    encode_frame,
    encode_reply,
    encode_request,
    volts_to_code,
)
from prctl.errors import BoardError, BoardOpenError
from tests.protocol.serial_examples import (
    AVR_HELLO,
    DOC,
    EXAMPLES,
    ex,
    only_frame,
    ref_frame,
)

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
