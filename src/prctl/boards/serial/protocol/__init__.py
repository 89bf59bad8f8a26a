"""The serial-bridge DAQ protocol (hal/serial-bridge/PROTOCOL.md), split by layer; no I/O.

PROTOCOL.md is the specification. This package and the firmware's ``protocol.c`` /
``device.c`` implement it byte for byte, and the tests under tests/protocol/ hold all
three to the document's worked examples, so none can drift alone. The layers, each
importing only those below it:

- ``framing``: sync, length, sequence, type, CRC; the resynchronising ``FrameDecoder``;
  the ``ErrorCode`` a receiver answers with (a refusal is a ``ProtocolError``);
- ``scaling``: codes and volts, device timestamps;
- ``codec``: ``MsgType``, ``Status``, the ``Message`` / ``Request[R]`` / ``Reply`` bases
  and their registry, ``encode_*`` / ``decode_*``;
- ``messages``: HELLO, EXCHANGE, ZERO, SET_WATCHDOG and ERROR, each a frozen dataclass;
- ``host``: ``HostSession`` for the ``serial://`` backend (in use: ``serial.link.Link``);
- ``device``: ``DeviceSession`` for the emulator (in use: ``serial.emulator``).

The host's contract: ``session.start(request)`` gives a ``Pending[R]`` whose ``wire``
is sent and which is fed the bytes read until it returns the typed reply (``stall()``
when bytes stop mid-frame, ``timed_out()`` for the ``BoardTimeoutError``). ``feed``
raises ``BoardError`` on a wrong sequence number, an ERROR reply or a reply of the
wrong type, after resynchronising the session; the caller then also drops the port's
input. After a timeout, a caller that retries drops the input and calls
``session.resync()`` first; one that does not lets the late reply fail the next
request, which is what the control loop wants. The device's: ``DeviceSession.feed``
yields each request with its sequence number, or the ERROR reply due instead; only an
accepted one feeds the watchdog.
"""

from prctl.boards.serial.protocol.codec import (
    NO_STATUS,
    Message,
    MsgType,
    Reply,
    Request,
    Status,
    decode_reply,
    decode_request,
    encode_reply,
    encode_request,
)
from prctl.boards.serial.protocol.device import DeviceSession, Incoming
from prctl.boards.serial.protocol.framing import (
    INTER_BYTE_TIMEOUT_MS,
    MAX_FRAME,
    MAX_PAYLOAD,
    SYNC,
    CrcFailure,
    DecoderStats,
    ErrorCode,
    Frame,
    FrameDecoder,
    crc16,
    encode_frame,
    next_seq,
)
from prctl.boards.serial.protocol.host import LATE_WINDOW, HostSession, Pending
from prctl.boards.serial.protocol.messages import (
    DEFAULT_WATCHDOG_MS,
    MAX_AI_CHANNELS,
    MAX_AO_CHANNELS,
    MAX_DEVICE_ID,
    MAX_WATCHDOG_MS,
    PROTOCOL_VERSION,
    ErrorReply,
    ExchangeReply,
    ExchangeRequest,
    HelloReply,
    HelloRequest,
    SetWatchdogReply,
    SetWatchdogRequest,
    ZeroReply,
    ZeroRequest,
)
from prctl.boards.serial.protocol.scaling import code_to_volts, elapsed_us, volts_to_code

__all__ = [
    "DEFAULT_WATCHDOG_MS",
    "INTER_BYTE_TIMEOUT_MS",
    "LATE_WINDOW",
    "MAX_AI_CHANNELS",
    "MAX_AO_CHANNELS",
    "MAX_DEVICE_ID",
    "MAX_FRAME",
    "MAX_PAYLOAD",
    "MAX_WATCHDOG_MS",
    "NO_STATUS",
    "PROTOCOL_VERSION",
    "SYNC",
    "CrcFailure",
    "DecoderStats",
    "DeviceSession",
    "ErrorCode",
    "ErrorReply",
    "ExchangeReply",
    "ExchangeRequest",
    "Frame",
    "FrameDecoder",
    "HelloReply",
    "HelloRequest",
    "HostSession",
    "Incoming",
    "Message",
    "MsgType",
    "Pending",
    "Reply",
    "Request",
    "SetWatchdogReply",
    "SetWatchdogRequest",
    "Status",
    "ZeroReply",
    "ZeroRequest",
    "code_to_volts",
    "crc16",
    "decode_reply",
    "decode_request",
    "elapsed_us",
    "encode_frame",
    "encode_reply",
    "encode_request",
    "next_seq",
    "volts_to_code",
]
