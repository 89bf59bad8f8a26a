"""Framing: bytes to frames and back, both sides (PROTOCOL.md, "Framing").

The lowest layer knows nothing of what a payload means: sync, length, sequence number,
type byte, CRC, and the resynchronising receiver. It also holds the error codes a
receiver answers with and the integer range check, because every layer above refuses
a bad field in the same terms (a `ProtocolError` carrying the code).
"""

from __future__ import annotations

import binascii
from dataclasses import dataclass, replace
from enum import IntEnum

from prctl.errors import ProtocolError

SYNC = b"\xa5\x5a"
#: sync, length, sequence, type
HEADER_LEN = 5
CRC_LEN = 2
OVERHEAD = HEADER_LEN + CRC_LEN
#: A length byte above this is garbage: it bounds how long a false sync can hold back
#: a real frame behind it (at most MAX_FRAME bytes).
MAX_PAYLOAD = 64
MAX_FRAME = OVERHEAD + MAX_PAYLOAD
#: Silence mid-frame after which a receiver gives up on the partial frame.
INTER_BYTE_TIMEOUT_MS = 2

U8 = 0xFF
U16 = 0xFFFF
U32 = 0xFFFFFFFF


class ErrorCode(IntEnum):
    BAD_CRC = 0x01
    BAD_LENGTH = 0x02
    UNKNOWN_TYPE = 0x03
    BAD_VALUE = 0x04


def bad_value(message: str) -> ProtocolError:
    return ProtocolError(message, code=ErrorCode.BAD_VALUE)


def check_int(name: str, value: int, lo: int, hi: int) -> None:
    # bool is an int; a True that became code 1 would be a silent host bug.
    if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
        raise bad_value(f"{name} {value!r} is outside {lo}..{hi}")


def crc16(data: bytes | bytearray | memoryview, crc: int = 0xFFFF) -> int:
    """CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF, no reflection, no final xor)."""
    # The stdlib's crc_hqx is exactly this CRC, in C; the tests check it against an
    # independent bitwise implementation and the firmware's.
    return binascii.crc_hqx(data, crc)


def encode_frame(seq: int, msg_type: int, payload: bytes = b"") -> bytes:
    """One frame: sync, length, seq, type, payload, CRC (big-endian) over length..payload."""
    check_int("sequence number", seq, 0, U8)
    check_int("message type", msg_type, 0, U8)
    if len(payload) > MAX_PAYLOAD:
        raise ProtocolError(
            f"payload of {len(payload)} bytes exceeds {MAX_PAYLOAD}", code=ErrorCode.BAD_LENGTH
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
        check_int("max_payload", max_payload, 0, U8)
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


def next_seq(seq: int) -> int:
    return (seq + 1) & U8
