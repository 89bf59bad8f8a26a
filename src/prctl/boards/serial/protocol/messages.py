"""Messages: what each frame type's payload means (PROTOCOL.md, "Messages").

Every message is a frozen dataclass that validates its fields on construction and
knows its own payload both ways, so an invalid value can exist on neither side. Each
request is defined after its reply because it names the reply's class (`REPLY`).
"""

from __future__ import annotations

import struct
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import ClassVar, Self

from prctl.boards.serial.protocol.codec import (
    NO_STATUS,
    Message,
    MsgType,
    Reply,
    Request,
    Status,
    register_reply,
    register_request,
)
from prctl.boards.serial.protocol.framing import U8, U16, U32, ErrorCode, bad_value, check_int
from prctl.boards.serial.protocol.scaling import code_to_volts, volts_to_code
from prctl.errors import BoardError, BoardOpenError, ProtocolError

PROTOCOL_VERSION = 1
MAX_AI_CHANNELS = 16
MAX_AO_CHANNELS = 8
MAX_DEVICE_ID = 32
DEFAULT_WATCHDOG_MS = 50
#: Longer would let a host bug leave the amplifier driven for up to a minute after a hang.
MAX_WATCHDOG_MS = 1000


def _expect_len(msg_type: MsgType, payload: bytes, lo: int, hi: int | None = None) -> None:
    hi = lo if hi is None else hi
    if not lo <= len(payload) <= hi:
        want = str(lo) if lo == hi else f"{lo}..{hi}"
        raise ProtocolError(
            f"{msg_type.name} payload is {len(payload)} bytes, expected {want}",
            code=ErrorCode.BAD_LENGTH,
        )


@dataclass(frozen=True)
class _Empty(Message):
    """A request that is its type byte alone."""

    def payload(self) -> bytes:
        return b""

    @classmethod
    def from_payload(cls, payload: bytes) -> Self:
        _expect_len(cls.TYPE, payload, 0)
        return cls()


_HELLO = struct.Struct("<BBBBBhhhhH")


@register_reply
@dataclass(frozen=True)
class HelloReply(Reply):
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
        check_int("protocol version", self.version, 0, U8)
        check_int("A/D channel count", self.ai_channels, 1, MAX_AI_CHANNELS)
        check_int("D/A channel count", self.ao_channels, 1, MAX_AO_CHANNELS)
        check_int("A/D resolution", self.ai_bits, 1, 16)
        check_int("D/A resolution", self.ao_bits, 1, 16)
        for name, (lo, hi) in (("A/D", self.ai_range_mv), ("D/A", self.ao_range_mv)):
            check_int(f"{name} range minimum (mV)", lo, -0x8000, 0x7FFF)
            check_int(f"{name} range maximum (mV)", hi, -0x8000, 0x7FFF)
            if lo >= hi:
                raise bad_value(f"{name} range {lo}..{hi} mV is empty")
        check_int("watchdog timeout (ms)", self.watchdog_ms, 1, U16)
        if len(self.device_id) > MAX_DEVICE_ID or not all(
            " " <= ch <= "~" for ch in self.device_id
        ):
            raise bad_value(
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


@register_request
@dataclass(frozen=True)
class HelloRequest(_Empty, Request[HelloReply]):
    TYPE: ClassVar[MsgType] = MsgType.HELLO
    REPLY: ClassVar[type[Reply]] = HelloReply


def _pack_codes(codes: Iterable[int]) -> bytes:
    return b"".join(c.to_bytes(2, "little") for c in codes)


def _unpack_codes(data: bytes) -> tuple[int, ...]:
    return tuple(int.from_bytes(data[k : k + 2], "little") for k in range(0, len(data), 2))


def _codes_tuple(name: str, codes: Iterable[int], most: int) -> tuple[int, ...]:
    out = tuple(codes)
    if not 1 <= len(out) <= most:
        raise ProtocolError(
            f"{len(out)} {name} codes; 1..{most} allowed", code=ErrorCode.BAD_LENGTH
        )
    for c in out:
        check_int(f"{name} code", c, 0, U16)
    return out


@register_reply
@dataclass(frozen=True)
class ExchangeReply(Reply):
    """Inputs sampled when the request arrived, before its outputs were applied."""

    TYPE: ClassVar[MsgType] = MsgType.EXCHANGE_REPLY
    ai_codes: tuple[int, ...]
    #: device clock when the channel-0 conversion started, modulo 2**32
    timestamp_us: int
    status: Status = NO_STATUS

    def __post_init__(self) -> None:
        object.__setattr__(self, "ai_codes", _codes_tuple("A/D", self.ai_codes, MAX_AI_CHANNELS))
        check_int("timestamp (us)", self.timestamp_us, 0, U32)
        check_int("status", int(self.status), 0, U8)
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
            raise ProtocolError(
                f"EXCHANGE_REPLY payload of {len(payload)} bytes is not codes + 5",
                code=ErrorCode.BAD_LENGTH,
            )
        return cls(
            ai_codes=_unpack_codes(payload[:n]),
            timestamp_us=int.from_bytes(payload[n : n + 4], "little"),
            status=Status(payload[n + 4]),
        )


@register_request
@dataclass(frozen=True)
class ExchangeRequest(Request[ExchangeReply]):
    """Set the D/A outputs and read the A/D inputs in one round trip.

    Any uint16 is legal on the wire: the device clamps to its full code and reports
    ``Status.OUTPUT_CLAMPED``, so a host bug drives a limit rather than wrapping.
    """

    TYPE: ClassVar[MsgType] = MsgType.EXCHANGE
    REPLY: ClassVar[type[Reply]] = ExchangeReply
    ao_codes: tuple[int, ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "ao_codes", _codes_tuple("D/A", self.ao_codes, MAX_AO_CHANNELS))

    def payload(self) -> bytes:
        return _pack_codes(self.ao_codes)

    @classmethod
    def from_payload(cls, payload: bytes) -> Self:
        if len(payload) % 2:
            raise ProtocolError(
                f"EXCHANGE payload of {len(payload)} bytes is not whole codes",
                code=ErrorCode.BAD_LENGTH,
            )
        return cls(_unpack_codes(payload))


@register_reply
@dataclass(frozen=True)
class ZeroReply(Reply):
    """The ack, carrying the latched status so a trip is not lost by zeroing after it."""

    TYPE: ClassVar[MsgType] = MsgType.ZERO_REPLY
    status: Status = NO_STATUS

    def __post_init__(self) -> None:
        check_int("status", int(self.status), 0, U8)
        object.__setattr__(self, "status", Status(self.status))

    def payload(self) -> bytes:
        return bytes((int(self.status),))

    @classmethod
    def from_payload(cls, payload: bytes) -> Self:
        _expect_len(cls.TYPE, payload, 1)
        return cls(Status(payload[0]))


@register_request
@dataclass(frozen=True)
class ZeroRequest(_Empty, Request[ZeroReply]):
    TYPE: ClassVar[MsgType] = MsgType.ZERO
    REPLY: ClassVar[type[Reply]] = ZeroReply


@dataclass(frozen=True)
class _WatchdogTimeout(Message):
    """A watchdog timeout in ms: what SET_WATCHDOG asks for and its reply confirms."""

    timeout_ms: int

    def __post_init__(self) -> None:
        # 0 would mean "never": the one setting that defeats the device's only defence.
        check_int("watchdog timeout (ms)", self.timeout_ms, 1, MAX_WATCHDOG_MS)

    def payload(self) -> bytes:
        return self.timeout_ms.to_bytes(2, "little")

    @classmethod
    def from_payload(cls, payload: bytes) -> Self:
        _expect_len(cls.TYPE, payload, 2)
        return cls(int.from_bytes(payload, "little"))


@register_reply
@dataclass(frozen=True)
class SetWatchdogReply(_WatchdogTimeout, Reply):
    """Echoes the timeout now in force."""

    TYPE: ClassVar[MsgType] = MsgType.SET_WATCHDOG_REPLY


@register_request
@dataclass(frozen=True)
class SetWatchdogRequest(_WatchdogTimeout, Request[SetWatchdogReply]):
    TYPE: ClassVar[MsgType] = MsgType.SET_WATCHDOG
    REPLY: ClassVar[type[Reply]] = SetWatchdogReply
    timeout_ms: int = DEFAULT_WATCHDOG_MS


@register_reply
@dataclass(frozen=True)
class ErrorReply(Reply):
    """The device refused a request; ``code`` is usually an ``ErrorCode``."""

    TYPE: ClassVar[MsgType] = MsgType.ERROR
    code: int
    #: the refused request's type byte (as received, so untrusted after BAD_CRC)
    request_type: int

    def __post_init__(self) -> None:
        check_int("error code", self.code, 0, U8)
        check_int("request type", self.request_type, 0, U8)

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
