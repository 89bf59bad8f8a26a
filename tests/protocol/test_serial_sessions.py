"""The serial-bridge sessions: the host matching replies, the device answering frames."""

from __future__ import annotations

import pytest

from prctl.boards.serial.protocol import (
    DeviceSession,
    ErrorCode,
    ErrorReply,
    ExchangeReply,
    ExchangeRequest,
    HelloRequest,
    HostSession,
    Incoming,
    MsgType,
    SetWatchdogRequest,
    Status,
    ZeroReply,
    ZeroRequest,
    encode_reply,
    encode_request,
)
from prctl.errors import BoardError, BoardTimeoutError
from tests.protocol.serial_examples import (
    AVR_HELLO,
    EXCHANGE,
    HELLO,
    ex,
)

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
