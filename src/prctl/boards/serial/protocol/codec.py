"""The message layer's machinery: type bytes, the status byte, and the registry.

A request names the class of its reply in its type (`Request[R]`, with `REPLY`), which
is what lets `HostSession.start` return a `Pending[R]` with no per-message overloads;
the `register_request` / `register_reply` class decorators are what the decoders
know. Adding a message is therefore its type bytes in `MsgType` and its request and
reply classes in `messages`, each registered (and the emulator's answer to it).
"""

from __future__ import annotations

from enum import IntEnum, IntFlag
from typing import Any, ClassVar, Generic, Self, TypeVar, cast

from prctl.boards.serial.protocol.framing import ErrorCode, Frame, encode_frame
from prctl.errors import BoardError, ProtocolError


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


class Status(IntFlag):
    """The status byte of EXCHANGE and ZERO replies; bits 3..7 are reserved."""

    WATCHDOG_TRIPPED = 0x01
    OUTPUT_CLAMPED = 0x02
    RX_DISCARDED = 0x04


NO_STATUS = Status(0)


class Message:
    """A payload with its type byte: ``payload()`` and ``from_payload()`` invert each other."""

    TYPE: ClassVar[MsgType]

    def payload(self) -> bytes:
        raise NotImplementedError

    @classmethod
    def from_payload(cls, payload: bytes) -> Self:
        raise NotImplementedError


class Reply(Message):
    """A device-to-host message."""


R = TypeVar("R", bound=Reply)


class Request(Message, Generic[R]):
    """A host-to-device message whose answer is an ``R`` (``REPLY``)."""

    REPLY: ClassVar[type[Reply]]

    def answer(self, reply: Reply) -> R:
        """``reply`` as this request's answer; a reply of another type is refused."""
        if not isinstance(reply, self.REPLY):
            raise BoardError(f"{self.TYPE.name} answered with {reply.TYPE.name}")
        return cast(R, reply)


_REQUESTS: dict[int, type[Request[Any]]] = {}
_REPLIES: dict[int, type[Reply]] = {}
RequestT = TypeVar("RequestT", bound=type[Request[Any]])
ReplyT = TypeVar("ReplyT", bound=type[Reply])


def register_request(cls: RequestT) -> RequestT:
    """Register a request class: what `decode_request` knows (a class decorator)."""
    _REQUESTS[cls.TYPE] = cls
    return cls


def register_reply(cls: ReplyT) -> ReplyT:
    """Register a reply class: what `decode_reply` knows (a class decorator)."""
    _REPLIES[cls.TYPE] = cls
    return cls


def encode_request(seq: int, request: Request[Any]) -> bytes:
    return encode_frame(seq, request.TYPE, request.payload())


def encode_reply(seq: int, reply: Reply) -> bytes:
    """``seq`` must be the request's: the host matches replies by it."""
    return encode_frame(seq, reply.TYPE, reply.payload())


def decode_request(frame: Frame) -> Request[Any]:
    cls = _REQUESTS.get(frame.msg_type)
    if cls is None:
        raise ProtocolError(
            f"unknown request type 0x{frame.msg_type:02X}", code=ErrorCode.UNKNOWN_TYPE
        )
    return cls.from_payload(frame.payload)


def decode_reply(frame: Frame) -> Reply:
    cls = _REPLIES.get(frame.msg_type)
    if cls is None:
        raise ProtocolError(
            f"unknown reply type 0x{frame.msg_type:02X}", code=ErrorCode.UNKNOWN_TYPE
        )
    return cls.from_payload(frame.payload)
