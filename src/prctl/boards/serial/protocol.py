"""Codec for the serial-bridge DAQ protocol (hal/serial-bridge/PROTOCOL.md); no I/O.

PROTOCOL.md is the specification. This module and the firmware's ``protocol.c`` /
``device.c`` implement it byte for byte, and tests/protocol/test_serial_protocol.py
holds all three to the document's worked examples, so none can drift alone.

API
===

Framing, both sides:

- ``crc16(data) -> int``: CRC-16/CCITT-FALSE over the length byte through the payload.
- ``encode_frame(seq, msg_type, payload) -> bytes``: one complete frame.
- ``Frame(seq, msg_type, payload)``: a received frame whose CRC checked.
- ``FrameDecoder``: incremental. ``feed(data) -> list[Frame]``; ``flush()`` when the
  inter-byte timeout expires; ``stats`` counts frames, discarded bytes, bad CRCs and
  oversize lengths; ``feed_events``/``flush_events`` also return ``CrcFailure``.

Messages are frozen dataclasses with ``TYPE``, ``payload()`` and ``from_payload()``:

- requests: ``HelloRequest``, ``ExchangeRequest``, ``ZeroRequest``,
  ``SetWatchdogRequest`` (union ``Request``);
- replies: ``HelloReply``, ``ExchangeReply``, ``ZeroReply``, ``SetWatchdogReply``,
  ``ErrorReply`` (union ``Reply``);
- ``encode_request(seq, request)``, ``encode_reply(seq, reply)``;
- ``decode_request(frame)`` (device side) and ``decode_reply(frame)`` (host side)
  raise ``BoardError`` whose ``code`` is the ``ErrorCode`` a device answers with;
- ``MsgType``, ``ErrorCode``, and ``Status`` (the status byte as an ``IntFlag``).

Host side, for the ``serial://`` backend::

    session = HostSession()
    pending = session.start(HelloRequest())          # Pending[HelloReply]
    port.write(pending.wire)
    while (info := pending.feed(port.read(port.in_waiting or 1))) is None:
        if waited > timeout:
            raise pending.timed_out(waited)          # a BoardTimeoutError
    info.require(ai_channels=4, ao_channels=2)       # BoardOpenError if not
    pending = session.start(ExchangeRequest(info.ao_codes((v0, v1))))
    ...                                              # -> ExchangeReply
    reply.raise_for_status()                         # watchdog trip, clamping
    volts = info.ai_volts(reply.ai_codes)

``Pending.feed`` raises ``BoardError`` on a wrong sequence number, an ERROR reply or
a reply of the wrong type, after resynchronising the session; the backend should
then also drop the port's input buffer. After a timeout, a backend that retries (HELLO
while an Arduino boots) drops the input buffer and calls ``session.resync()`` first;
otherwise the late reply fails the next request, which is what the control loop wants.
``Pending.stall()`` is for when bytes stop arriving mid-frame.

Device side, for an emulator::

    device = DeviceSession(ao_channels=2)
    for item in device.feed(data):                   # device.stall() on a gap
        if isinstance(item.message, ErrorReply):
            port.write(encode_reply(item.seq, item.message))
        ...                                          # item.accepted feeds the watchdog
    device.take_rx_discarded()                       # -> Status.RX_DISCARDED

Scaling: ``volts_to_code`` / ``code_to_volts`` for any resolution and range, and
``HelloReply.ai_volts`` / ``ao_codes`` / ``ao_zero_code`` with the device's own.
``elapsed_us`` subtracts device timestamps modulo 2**32.
"""

from __future__ import annotations

import binascii
import math
import struct
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, replace
from enum import IntEnum, IntFlag
from typing import Any, ClassVar, Generic, Self, TypeAlias, TypeVar, overload

from prctl.errors import BoardError, BoardOpenError, BoardTimeoutError

PROTOCOL_VERSION = 1
SYNC = b"\xa5\x5a"
#: sync, length, sequence, type
HEADER_LEN = 5
CRC_LEN = 2
OVERHEAD = HEADER_LEN + CRC_LEN
#: A length byte above this is garbage: it bounds how long a false sync can hold back
#: a real frame behind it (at most MAX_FRAME bytes).
MAX_PAYLOAD = 64
MAX_FRAME = OVERHEAD + MAX_PAYLOAD
MAX_AI_CHANNELS = 16
MAX_AO_CHANNELS = 8
MAX_DEVICE_ID = 32
DEFAULT_WATCHDOG_MS = 50
#: Longer would let a host bug leave the amplifier driven for up to a minute after a hang.
MAX_WATCHDOG_MS = 1000
#: Silence mid-frame after which a receiver gives up on the partial frame.
INTER_BYTE_TIMEOUT_MS = 2

_U8 = 0xFF
_U16 = 0xFFFF
_U32 = 0xFFFFFFFF


class MsgType(IntEnum):
    HELLO = 0x01
    EXCHANGE = 0x02
    ZERO = 0x03
    SET_WATCHDOG = 0x04
    HELLO_REPLY = 0x81
    EXCHANGE_REPLY = 0x82
    ZERO_REPLY = 0x83
    SET_WATCHDOG_REPLY = 0x84
    ERROR = 0xFF


class ErrorCode(IntEnum):
    BAD_CRC = 0x01
    BAD_LENGTH = 0x02
    UNKNOWN_TYPE = 0x03
    BAD_VALUE = 0x04


class Status(IntFlag):
    """The status byte of EXCHANGE and ZERO replies; bits 3..7 are reserved."""

    WATCHDOG_TRIPPED = 0x01
    OUTPUT_CLAMPED = 0x02
    RX_DISCARDED = 0x04


NO_STATUS = Status(0)


def _bad_value(message: str) -> BoardError:
    return BoardError(message, code=ErrorCode.BAD_VALUE)


def _check_int(name: str, value: int, lo: int, hi: int) -> None:
    # bool is an int; a True that became code 1 would be a silent host bug.
    if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
        raise _bad_value(f"{name} {value!r} is outside {lo}..{hi}")


# ---------------------------------------------------------------------------------
# Framing


def crc16(data: bytes | bytearray | memoryview, crc: int = 0xFFFF) -> int:
    """CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF, no reflection, no final xor)."""
    # The stdlib's crc_hqx is exactly this CRC, in C; the tests check it against an
    # independent bitwise implementation and the firmware's.
    return binascii.crc_hqx(data, crc)


def encode_frame(seq: int, msg_type: int, payload: bytes = b"") -> bytes:
    """One frame: sync, length, seq, type, payload, CRC (big-endian) over length..payload."""
    _check_int("sequence number", seq, 0, _U8)
    _check_int("message type", msg_type, 0, _U8)
    if len(payload) > MAX_PAYLOAD:
        raise BoardError(
            f"payload of {len(payload)} bytes exceeds {MAX_PAYLOAD}",
            code=ErrorCode.BAD_LENGTH,
        )
    body = bytes((len(payload), seq, msg_type)) + bytes(payload)
    return SYNC + body + crc16(body).to_bytes(2, "big")


@dataclass(frozen=True)
class Frame:
    """A frame whose length bound and CRC checked; its payload is not yet parsed."""

    seq: int
    msg_type: int
    payload: bytes = b""

    def encode(self) -> bytes:
        return encode_frame(self.seq, self.msg_type, self.payload)


@dataclass(frozen=True)
class CrcFailure:
    """A complete candidate frame whose CRC did not match; its header is untrusted."""

    seq: int
    msg_type: int


@dataclass
class DecoderStats:
    frames: int = 0
    #: every byte not delivered inside a valid frame
    discarded_bytes: int = 0
    bad_crc: int = 0
    #: length bytes above the decoder's bound
    bad_length: int = 0


class FrameDecoder:
    """Turns a byte stream into frames, resynchronising after garbage.

    The rule (PROTOCOL.md, "Receiving and resynchronising") is applied only when the
    bytes it needs are present, so the result does not depend on how the stream is cut
    into ``feed`` calls. A candidate that fails (length above ``max_payload`` or bad
    CRC) loses only its first byte and the scan restarts right after it, so a real frame
    that a false sync swallowed is still found.
    """

    def __init__(self, max_payload: int = MAX_PAYLOAD) -> None:
        _check_int("max_payload", max_payload, 0, _U8)
        self._max_payload = max_payload
        self._buf = bytearray()
        self._stats = DecoderStats()

    @property
    def stats(self) -> DecoderStats:
        """A snapshot; counters only grow."""
        return replace(self._stats)

    @property
    def pending(self) -> int:
        """Bytes held back as the possible start of a frame."""
        return len(self._buf)

    def feed(self, data: bytes | bytearray | memoryview) -> list[Frame]:
        return [e for e in self.feed_events(data) if isinstance(e, Frame)]

    def feed_events(self, data: bytes | bytearray | memoryview) -> list[Frame | CrcFailure]:
        self._buf += data
        return self._scan(stalled=False)

    def flush(self) -> list[Frame]:
        """The stream went quiet: treat what is held back as garbage, keep what it hid."""
        return [e for e in self.flush_events() if isinstance(e, Frame)]

    def flush_events(self) -> list[Frame | CrcFailure]:
        return self._scan(stalled=True)

    def reset(self) -> None:
        """Forget held-back bytes, as after the port's input buffer was dropped."""
        self._stats.discarded_bytes += len(self._buf)
        self._buf.clear()

    def _scan(self, *, stalled: bool) -> list[Frame | CrcFailure]:
        buf = self._buf
        n = len(buf)
        st = self._stats
        events: list[Frame | CrcFailure] = []
        i = 0
        while i < n:
            p = buf.find(SYNC, i)
            if p < 0:
                # A final lone first sync byte may be completed by the next feed.
                p = n - 1 if buf[n - 1] == SYNC[0] else n
            st.discarded_bytes += p - i
            i = p
            if i >= n:
                break
            if n - i < 3:
                if not stalled:
                    break
                st.discarded_bytes += 1
                i += 1
                continue
            length = buf[i + 2]
            if length > self._max_payload:
                st.bad_length += 1
                st.discarded_bytes += 1
                i += 1
                continue
            end = i + OVERHEAD + length
            if end > n:
                if not stalled:
                    break
                st.discarded_bytes += 1
                i += 1
                continue
            if crc16(memoryview(buf)[i + 2 : end - 2]) == (buf[end - 2] << 8 | buf[end - 1]):
                st.frames += 1
                events.append(Frame(buf[i + 3], buf[i + 4], bytes(buf[i + 5 : end - 2])))
                i = end
            else:
                st.bad_crc += 1
                st.discarded_bytes += 1
                events.append(CrcFailure(buf[i + 3], buf[i + 4]))
                i += 1
        del buf[:i]
        return events


# ---------------------------------------------------------------------------------
# Scaling


def volts_to_code(volts: float, *, bits: int = 12, lo_v: float = -5.0, hi_v: float = 5.0) -> int:
    """The nearest code, clamped to 0..2**bits-1; an exact half rounds up.

    Half-up rather than Python's half-even so that every implementation of the
    protocol (the firmware included) agrees on the tie 0 V -> 2048 at 12 bits.
    """
    if not math.isfinite(volts):
        raise _bad_value(f"cannot convert {volts} V to a D/A code")
    full = (1 << bits) - 1
    x = (volts - lo_v) / (hi_v - lo_v) * full
    return math.floor(min(max(x, 0.0), float(full)) + 0.5)


def code_to_volts(code: int, *, bits: int = 12, lo_v: float = -5.0, hi_v: float = 5.0) -> float:
    full = (1 << bits) - 1
    _check_int(f"{bits}-bit code", code, 0, full)
    return lo_v + code * (hi_v - lo_v) / full


def elapsed_us(earlier: int, later: int) -> int:
    """Microseconds from one device timestamp to a later one, across the 2**32 wrap."""
    return (later - earlier) & _U32


def next_seq(seq: int) -> int:
    return (seq + 1) & _U8


# ---------------------------------------------------------------------------------
# Messages


def _expect_len(msg_type: MsgType, payload: bytes, lo: int, hi: int | None = None) -> None:
    hi = lo if hi is None else hi
    if not lo <= len(payload) <= hi:
        want = str(lo) if lo == hi else f"{lo}..{hi}"
        raise BoardError(
            f"{msg_type.name} payload is {len(payload)} bytes, expected {want}",
            code=ErrorCode.BAD_LENGTH,
        )


class _Message:
    TYPE: ClassVar[MsgType]

    def payload(self) -> bytes:
        raise NotImplementedError


@dataclass(frozen=True)
class _Empty(_Message):
    """A request that is its type byte alone."""

    def payload(self) -> bytes:
        return b""

    @classmethod
    def from_payload(cls, payload: bytes) -> Self:
        _expect_len(cls.TYPE, payload, 0)
        return cls()


@dataclass(frozen=True)
class HelloRequest(_Empty):
    TYPE: ClassVar[MsgType] = MsgType.HELLO


_HELLO = struct.Struct("<BBBBBhhhhH")


@dataclass(frozen=True)
class HelloReply(_Message):
    """What the device is: codes map linearly, code 0 to ``*_range_mv[0]`` and the full
    code 2**bits-1 to ``*_range_mv[1]``."""

    TYPE: ClassVar[MsgType] = MsgType.HELLO_REPLY
    version: int
    ai_channels: int
    ao_channels: int
    ai_bits: int
    ao_bits: int
    ai_range_mv: tuple[int, int]
    ao_range_mv: tuple[int, int]
    watchdog_ms: int
    device_id: str

    def __post_init__(self) -> None:
        _check_int("protocol version", self.version, 0, _U8)
        _check_int("A/D channel count", self.ai_channels, 1, MAX_AI_CHANNELS)
        _check_int("D/A channel count", self.ao_channels, 1, MAX_AO_CHANNELS)
        _check_int("A/D resolution", self.ai_bits, 1, 16)
        _check_int("D/A resolution", self.ao_bits, 1, 16)
        for name, (lo, hi) in (("A/D", self.ai_range_mv), ("D/A", self.ao_range_mv)):
            _check_int(f"{name} range minimum (mV)", lo, -0x8000, 0x7FFF)
            _check_int(f"{name} range maximum (mV)", hi, -0x8000, 0x7FFF)
            if lo >= hi:
                raise _bad_value(f"{name} range {lo}..{hi} mV is empty")
        _check_int("watchdog timeout (ms)", self.watchdog_ms, 1, _U16)
        if len(self.device_id) > MAX_DEVICE_ID or not all(
            " " <= ch <= "~" for ch in self.device_id
        ):
            raise _bad_value(
                f"device id {self.device_id!r} is not printable ASCII of at most "
                f"{MAX_DEVICE_ID} characters"
            )

    def payload(self) -> bytes:
        fixed = _HELLO.pack(
            self.version,
            self.ai_channels,
            self.ao_channels,
            self.ai_bits,
            self.ao_bits,
            *self.ai_range_mv,
            *self.ao_range_mv,
            self.watchdog_ms,
        )
        return fixed + self.device_id.encode("ascii")

    @classmethod
    def from_payload(cls, payload: bytes) -> Self:
        _expect_len(cls.TYPE, payload, _HELLO.size, _HELLO.size + MAX_DEVICE_ID)
        v, nai, nao, aib, aob, ailo, aihi, aolo, aohi, wd = _HELLO.unpack_from(payload)
        return cls(
            version=v,
            ai_channels=nai,
            ao_channels=nao,
            ai_bits=aib,
            ao_bits=aob,
            ai_range_mv=(ailo, aihi),
            ao_range_mv=(aolo, aohi),
            watchdog_ms=wd,
            device_id=payload[_HELLO.size :].decode("latin-1"),
        )

    @property
    def ai_range_v(self) -> tuple[float, float]:
        return (self.ai_range_mv[0] / 1000.0, self.ai_range_mv[1] / 1000.0)

    @property
    def ao_range_v(self) -> tuple[float, float]:
        return (self.ao_range_mv[0] / 1000.0, self.ao_range_mv[1] / 1000.0)

    @property
    def ao_zero_code(self) -> int:
        """The code for 0 V, which the device itself writes on ZERO and watchdog trip."""
        return volts_to_code(
            0.0, bits=self.ao_bits, lo_v=self.ao_range_v[0], hi_v=self.ao_range_v[1]
        )

    def ai_volts(self, codes: Sequence[int]) -> tuple[float, ...]:
        if len(codes) != self.ai_channels:
            raise BoardError(
                f"{len(codes)} A/D codes from a device with {self.ai_channels} channels"
            )
        lo, hi = self.ai_range_v
        try:
            return tuple(code_to_volts(c, bits=self.ai_bits, lo_v=lo, hi_v=hi) for c in codes)
        except BoardError as err:
            # The device sent a code its own resolution cannot produce.
            raise BoardError(f"A/D reading out of range: {err}") from err

    def ao_codes(self, volts: Sequence[float]) -> tuple[int, ...]:
        if len(volts) != self.ao_channels:
            raise BoardError(
                f"{len(volts)} D/A values for a device with {self.ao_channels} channels"
            )
        lo, hi = self.ao_range_v
        return tuple(volts_to_code(v, bits=self.ao_bits, lo_v=lo, hi_v=hi) for v in volts)

    def require(self, *, ai_channels: int, ao_channels: int) -> None:
        """Refuse a device this host cannot drive, before anything moves."""
        if self.version != PROTOCOL_VERSION:
            raise BoardOpenError(
                f"device {self.device_id!r} speaks protocol version {self.version}; "
                f"this host speaks {PROTOCOL_VERSION}: flash matching firmware"
            )
        if self.ai_channels < ai_channels or self.ao_channels < ao_channels:
            raise BoardOpenError(
                f"device {self.device_id!r} has {self.ai_channels} A/D and "
                f"{self.ao_channels} D/A channels; the rig needs {ai_channels} and "
                f"{ao_channels}"
            )


def _pack_codes(codes: Iterable[int]) -> bytes:
    return b"".join(c.to_bytes(2, "little") for c in codes)


def _unpack_codes(data: bytes) -> tuple[int, ...]:
    return tuple(int.from_bytes(data[k : k + 2], "little") for k in range(0, len(data), 2))


def _codes_tuple(name: str, codes: Iterable[int], most: int) -> tuple[int, ...]:
    out = tuple(codes)
    if not 1 <= len(out) <= most:
        raise BoardError(f"{len(out)} {name} codes; 1..{most} allowed", code=ErrorCode.BAD_LENGTH)
    for c in out:
        _check_int(f"{name} code", c, 0, _U16)
    return out


@dataclass(frozen=True)
class ExchangeRequest(_Message):
    """Set the D/A outputs and read the A/D inputs in one round trip.

    Any uint16 is legal on the wire: the device clamps to its full code and reports
    ``Status.OUTPUT_CLAMPED``, so a host bug drives a limit rather than wrapping.
    """

    TYPE: ClassVar[MsgType] = MsgType.EXCHANGE
    ao_codes: tuple[int, ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "ao_codes", _codes_tuple("D/A", self.ao_codes, MAX_AO_CHANNELS))

    def payload(self) -> bytes:
        return _pack_codes(self.ao_codes)

    @classmethod
    def from_payload(cls, payload: bytes) -> Self:
        if len(payload) % 2:
            raise BoardError(
                f"EXCHANGE payload of {len(payload)} bytes is not whole codes",
                code=ErrorCode.BAD_LENGTH,
            )
        return cls(_unpack_codes(payload))


@dataclass(frozen=True)
class ExchangeReply(_Message):
    """Inputs sampled when the request arrived, before its outputs were applied."""

    TYPE: ClassVar[MsgType] = MsgType.EXCHANGE_REPLY
    ai_codes: tuple[int, ...]
    #: device clock when the channel-0 conversion started, modulo 2**32
    timestamp_us: int
    status: Status = NO_STATUS

    def __post_init__(self) -> None:
        object.__setattr__(self, "ai_codes", _codes_tuple("A/D", self.ai_codes, MAX_AI_CHANNELS))
        _check_int("timestamp (us)", self.timestamp_us, 0, _U32)
        _check_int("status", int(self.status), 0, _U8)
        object.__setattr__(self, "status", Status(self.status))

    def payload(self) -> bytes:
        return (
            _pack_codes(self.ai_codes)
            + self.timestamp_us.to_bytes(4, "little")
            + bytes((int(self.status),))
        )

    def raise_for_status(self) -> None:
        """Raise for the flags after which the loop's outputs are not what it believes."""
        if Status.WATCHDOG_TRIPPED in self.status:
            raise BoardError(
                "the device's watchdog zeroed the outputs: the host was silent for longer "
                "than the watchdog timeout"
            )
        if Status.OUTPUT_CLAMPED in self.status:
            raise BoardError(
                "the device clamped a D/A code: host and device disagree on the code range"
            )

    @classmethod
    def from_payload(cls, payload: bytes) -> Self:
        n = len(payload) - 5
        if n < 2 or n % 2:
            raise BoardError(
                f"EXCHANGE_REPLY payload of {len(payload)} bytes is not codes + 5",
                code=ErrorCode.BAD_LENGTH,
            )
        return cls(
            ai_codes=_unpack_codes(payload[:n]),
            timestamp_us=int.from_bytes(payload[n : n + 4], "little"),
            status=Status(payload[n + 4]),
        )


@dataclass(frozen=True)
class ZeroRequest(_Empty):
    TYPE: ClassVar[MsgType] = MsgType.ZERO


@dataclass(frozen=True)
class ZeroReply(_Message):
    """The ack, carrying the latched status so a trip is not lost by zeroing after it."""

    TYPE: ClassVar[MsgType] = MsgType.ZERO_REPLY
    status: Status = NO_STATUS

    def __post_init__(self) -> None:
        _check_int("status", int(self.status), 0, _U8)
        object.__setattr__(self, "status", Status(self.status))

    def payload(self) -> bytes:
        return bytes((int(self.status),))

    @classmethod
    def from_payload(cls, payload: bytes) -> Self:
        _expect_len(cls.TYPE, payload, 1)
        return cls(Status(payload[0]))


@dataclass(frozen=True)
class _WatchdogTimeout(_Message):
    """A watchdog timeout in ms: what SET_WATCHDOG asks for and its reply confirms."""

    timeout_ms: int

    def __post_init__(self) -> None:
        # 0 would mean "never": the one setting that defeats the device's only defence.
        _check_int("watchdog timeout (ms)", self.timeout_ms, 1, MAX_WATCHDOG_MS)

    def payload(self) -> bytes:
        return self.timeout_ms.to_bytes(2, "little")

    @classmethod
    def from_payload(cls, payload: bytes) -> Self:
        _expect_len(cls.TYPE, payload, 2)
        return cls(int.from_bytes(payload, "little"))


@dataclass(frozen=True)
class SetWatchdogRequest(_WatchdogTimeout):
    TYPE: ClassVar[MsgType] = MsgType.SET_WATCHDOG
    timeout_ms: int = DEFAULT_WATCHDOG_MS


@dataclass(frozen=True)
class SetWatchdogReply(_WatchdogTimeout):
    """Echoes the timeout now in force."""

    TYPE: ClassVar[MsgType] = MsgType.SET_WATCHDOG_REPLY


@dataclass(frozen=True)
class ErrorReply(_Message):
    """The device refused a request; ``code`` is usually an ``ErrorCode``."""

    TYPE: ClassVar[MsgType] = MsgType.ERROR
    code: int
    #: the refused request's type byte (as received, so untrusted after BAD_CRC)
    request_type: int

    def __post_init__(self) -> None:
        _check_int("error code", self.code, 0, _U8)
        _check_int("request type", self.request_type, 0, _U8)

    def payload(self) -> bytes:
        return bytes((self.code, self.request_type))

    @classmethod
    def from_payload(cls, payload: bytes) -> Self:
        _expect_len(cls.TYPE, payload, 2)
        return cls(payload[0], payload[1])

    def describe(self) -> str:
        try:
            what = ErrorCode(self.code).name
        except ValueError:
            what = f"error 0x{self.code:02X}"
        try:
            req = MsgType(self.request_type).name
        except ValueError:
            req = f"type 0x{self.request_type:02X}"
        return f"device refused {req}: {what}"

    def to_error(self) -> BoardError:
        return BoardError(self.describe(), code=self.code)


Request: TypeAlias = HelloRequest | ExchangeRequest | ZeroRequest | SetWatchdogRequest
Reply: TypeAlias = HelloReply | ExchangeReply | ZeroReply | SetWatchdogReply | ErrorReply

_REQUESTS: dict[int, Callable[[bytes], Request]] = {
    MsgType.HELLO: HelloRequest.from_payload,
    MsgType.EXCHANGE: ExchangeRequest.from_payload,
    MsgType.ZERO: ZeroRequest.from_payload,
    MsgType.SET_WATCHDOG: SetWatchdogRequest.from_payload,
}
_REPLIES: dict[int, Callable[[bytes], Reply]] = {
    MsgType.HELLO_REPLY: HelloReply.from_payload,
    MsgType.EXCHANGE_REPLY: ExchangeReply.from_payload,
    MsgType.ZERO_REPLY: ZeroReply.from_payload,
    MsgType.SET_WATCHDOG_REPLY: SetWatchdogReply.from_payload,
    MsgType.ERROR: ErrorReply.from_payload,
}
_REPLY_FOR: dict[MsgType, type[Any]] = {
    MsgType.HELLO: HelloReply,
    MsgType.EXCHANGE: ExchangeReply,
    MsgType.ZERO: ZeroReply,
    MsgType.SET_WATCHDOG: SetWatchdogReply,
}


def encode_request(seq: int, request: Request) -> bytes:
    return encode_frame(seq, request.TYPE, request.payload())


def encode_reply(seq: int, reply: Reply) -> bytes:
    """``seq`` must be the request's: the host matches replies by it."""
    return encode_frame(seq, reply.TYPE, reply.payload())


def decode_request(frame: Frame) -> Request:
    decode = _REQUESTS.get(frame.msg_type)
    if decode is None:
        raise BoardError(
            f"unknown request type 0x{frame.msg_type:02X}", code=ErrorCode.UNKNOWN_TYPE
        )
    return decode(frame.payload)


def decode_reply(frame: Frame) -> Reply:
    decode = _REPLIES.get(frame.msg_type)
    if decode is None:
        raise BoardError(f"unknown reply type 0x{frame.msg_type:02X}", code=ErrorCode.UNKNOWN_TYPE)
    return decode(frame.payload)


# ---------------------------------------------------------------------------------
# Host side

R = TypeVar("R", bound=HelloReply | ExchangeReply | ZeroReply | SetWatchdogReply)

#: how many sequence numbers behind its own a recovery request looks for late replies
LATE_WINDOW = 8


def _late(seq: int, own: int) -> bool:
    """`seq` answers one of the `LATE_WINDOW` requests sent just before `own`."""
    return 0 < (own - seq) % 256 <= LATE_WINDOW


class Pending(Generic[R]):
    """One request on the wire, waiting for its reply (made by ``HostSession.start``)."""

    def __init__(
        self,
        session: HostSession,
        seq: int,
        request: Request,
        reply_type: type[R],
        *,
        skip_late: bool = False,
    ) -> None:
        self.session: HostSession = session
        self.seq: int = seq
        self.request: Request = request
        self.reply_type: type[R] = reply_type
        self.skip_late = skip_late
        #: the bytes to write to the port
        self.wire: bytes = encode_request(seq, request)
        self._reply: R | None = None
        self._stats_at_start = session.decoder.stats

    def feed(self, data: bytes | bytearray | memoryview) -> R | None:
        """The reply once it is complete, else None; raises BoardError on a bad one."""
        if self._reply is not None:
            return self._reply
        self._check_live()
        return self._match(self.session._frames(self.session.decoder.feed(data)))

    def stall(self) -> R | None:
        """Bytes stopped for the inter-byte timeout: rescan what a partial frame holds."""
        if self._reply is not None:
            return self._reply
        self._check_live()
        return self._match(self.session._frames(self.session.decoder.flush()))

    def timed_out(self, waited_s: float) -> BoardTimeoutError:
        """The error to raise when the reply is late; the request is abandoned."""
        now = self.session.decoder.stats
        was = self._stats_at_start
        self.session._abandon(self)
        return BoardTimeoutError(
            f"no reply to {self.request.TYPE.name} (seq {self.seq}) within "
            f"{waited_s * 1000:.1f} ms; meanwhile {now.discarded_bytes - was.discarded_bytes} "
            f"bytes discarded, {now.bad_crc - was.bad_crc} bad CRCs"
        )

    def _check_live(self) -> None:
        if self.session.outstanding is not self:
            raise BoardError(f"{self.request.TYPE.name} (seq {self.seq}) is no longer outstanding")

    def _match(self, frames: list[Frame]) -> R | None:
        for k, frame in enumerate(frames):
            if self.skip_late and _late(frame.seq, self.seq):
                continue
            try:
                reply = self._check(frame)
            except BoardError:
                # Whatever follows a bad reply cannot be trusted to line up either.
                self.session.resync()
                raise
            self.session._finish(self, frames[k + 1 :])
            self._reply = reply
            return reply
        return None

    def _check(self, frame: Frame) -> R:
        if frame.seq != self.seq:
            raise BoardError(
                f"reply with sequence {frame.seq} to {self.request.TYPE.name} "
                f"(seq {self.seq}): a stale or unsolicited frame"
            )
        reply = decode_reply(frame)
        if isinstance(reply, ErrorReply):
            raise reply.to_error()
        if not isinstance(reply, self.reply_type):
            raise BoardError(f"{self.request.TYPE.name} answered with {reply.TYPE.name}")
        return reply


class HostSession:
    """Numbers requests and matches replies; one request outstanding at a time.

    Strictly one at a time because a late reply is a timing failure the control loop
    must see: it arrives with an old sequence number and fails the next request.
    """

    def __init__(self, *, first_seq: int = 0, max_payload: int = MAX_PAYLOAD) -> None:
        _check_int("first sequence number", first_seq, 0, _U8)
        self.decoder = FrameDecoder(max_payload)
        self._seq = first_seq
        self._outstanding: Pending[Any] | None = None
        self._backlog: list[Frame] = []

    @property
    def outstanding(self) -> Pending[Any] | None:
        return self._outstanding

    @property
    def next_seq(self) -> int:
        return self._seq

    @overload
    def start(self, request: HelloRequest, *, skip_late: bool = ...) -> Pending[HelloReply]: ...
    @overload
    def start(
        self, request: ExchangeRequest, *, skip_late: bool = ...
    ) -> Pending[ExchangeReply]: ...
    @overload
    def start(self, request: ZeroRequest, *, skip_late: bool = ...) -> Pending[ZeroReply]: ...
    @overload
    def start(
        self, request: SetWatchdogRequest, *, skip_late: bool = ...
    ) -> Pending[SetWatchdogReply]: ...
    def start(self, request: Request, *, skip_late: bool = False) -> Pending[Any]:
        """Number a request. `skip_late`: drop replies to the requests sent just before
        it instead of failing on them; for recovery after a fault, when the replies the
        fault abandoned may still be on their way."""
        if self._outstanding is not None:
            raise BoardError(
                f"{self._outstanding.request.TYPE.name} (seq {self._outstanding.seq}) "
                "is still outstanding: wait for its reply or time it out"
            )
        seq = self._seq
        self._seq = next_seq(seq)
        pending: Pending[Any] = Pending(
            self, seq, request, _REPLY_FOR[request.TYPE], skip_late=skip_late
        )
        self._outstanding = pending
        return pending

    def resync(self) -> None:
        """Drop the outstanding request and everything received but not yet matched."""
        self.decoder.reset()
        self._backlog.clear()
        self._outstanding = None

    def _frames(self, new: list[Frame]) -> list[Frame]:
        frames = self._backlog + new
        self._backlog = []
        return frames

    def _finish(self, pending: Pending[Any], rest: list[Frame]) -> None:
        if self._outstanding is pending:
            self._outstanding = None
        # Kept so the next request sees them and fails on their sequence numbers.
        self._backlog = list(rest)

    def _abandon(self, pending: Pending[Any]) -> None:
        if self._outstanding is pending:
            self._outstanding = None


# ---------------------------------------------------------------------------------
# Device side


@dataclass(frozen=True)
class Incoming:
    """A request for the device to act on, or the ERROR reply to send instead."""

    seq: int
    message: Request | ErrorReply

    @property
    def accepted(self) -> bool:
        """Only accepted requests feed the device watchdog (PROTOCOL.md, "Watchdog")."""
        return not isinstance(self.message, ErrorReply)


class DeviceSession:
    """The device's receive side: frames to requests, with the ERROR replies due.

    At most one BAD_CRC reply is due between two CRC-valid frames, so line noise full
    of false syncs cannot make the device flood the host with errors.
    """

    def __init__(self, *, ao_channels: int = 2, max_payload: int = MAX_PAYLOAD) -> None:
        _check_int("D/A channel count", ao_channels, 1, MAX_AO_CHANNELS)
        self.decoder = FrameDecoder(max_payload)
        self._ao_channels = ao_channels
        self._crc_error_due = True
        self._discarded_reported = 0

    def feed(self, data: bytes | bytearray | memoryview) -> list[Incoming]:
        return self._handle(self.decoder.feed_events(data))

    def stall(self) -> list[Incoming]:
        """Call after INTER_BYTE_TIMEOUT_MS of silence with ``decoder.pending`` bytes."""
        return self._handle(self.decoder.flush_events())

    def take_rx_discarded(self) -> bool:
        """Whether bytes were discarded since the last call (``Status.RX_DISCARDED``).

        An emulator calls it for each EXCHANGE and ZERO reply, and on HELLO to clear it.
        """
        now = self.decoder.stats.discarded_bytes
        seen, self._discarded_reported = self._discarded_reported, now
        return now != seen

    def _handle(self, events: list[Frame | CrcFailure]) -> list[Incoming]:
        out: list[Incoming] = []
        for ev in events:
            if isinstance(ev, CrcFailure):
                if self._crc_error_due:
                    self._crc_error_due = False
                    out.append(Incoming(ev.seq, ErrorReply(ErrorCode.BAD_CRC, ev.msg_type)))
                continue
            self._crc_error_due = True
            try:
                request = decode_request(ev)
                if isinstance(request, ExchangeRequest) and (
                    len(request.ao_codes) != self._ao_channels
                ):
                    raise BoardError(
                        f"{len(request.ao_codes)} D/A codes for {self._ao_channels} channels",
                        code=ErrorCode.BAD_LENGTH,
                    )
            except BoardError as err:
                code = ErrorCode.BAD_VALUE if err.code is None else err.code
                out.append(Incoming(ev.seq, ErrorReply(code, ev.msg_type)))
                continue
            out.append(Incoming(ev.seq, request))
        return out
