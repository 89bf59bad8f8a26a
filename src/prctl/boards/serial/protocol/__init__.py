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
- ``host``: ``HostSession`` for the ``serial://`` backend;
- ``device``: ``DeviceSession`` for the emulator.

Host side::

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

Device side::

    device = DeviceSession(ao_channels=2)
    for item in device.feed(data):                   # device.stall() on a gap
        if isinstance(item.message, ErrorReply):
            port.write(encode_reply(item.seq, item.message))
        ...                                          # item.accepted feeds the watchdog
    device.take_rx_discarded()                       # -> Status.RX_DISCARDED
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
