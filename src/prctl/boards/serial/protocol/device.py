"""The device session: the receive side of a bridge, for the emulator (no I/O).

What the firmware's `device.c` does with received bytes, in Python: frames to
requests, or to the ERROR reply due instead. The emulator answers what it yields;
the tests hold it to the firmware's own transcript.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from prctl.boards.serial.protocol.codec import Request, decode_request
from prctl.boards.serial.protocol.framing import (
    MAX_PAYLOAD,
    CrcFailure,
    ErrorCode,
    Frame,
    FrameDecoder,
    check_int,
)
from prctl.boards.serial.protocol.messages import MAX_AO_CHANNELS, ErrorReply, ExchangeRequest
from prctl.errors import ProtocolError


@dataclass(frozen=True)
class Incoming:
    """A request for the device to act on, or the ERROR reply to send instead."""

    seq: int
    message: Request[Any] | ErrorReply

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
        check_int("D/A channel count", ao_channels, 1, MAX_AO_CHANNELS)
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
                    raise ProtocolError(
                        f"{len(request.ao_codes)} D/A codes for {self._ao_channels} channels",
                        code=ErrorCode.BAD_LENGTH,
                    )
            except ProtocolError as err:
                out.append(Incoming(ev.seq, ErrorReply(err.code, ev.msg_type)))
                continue
            out.append(Incoming(ev.seq, request))
        return out
