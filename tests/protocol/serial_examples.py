"""PROTOCOL.md's worked examples and an independent frame encoder, for the serial tests.

Expected bytes are literals worked out by hand from PROTOCOL.md (and checked against an
independent bitwise CRC), never computed by the code under test.
"""

from __future__ import annotations

from pathlib import Path

from prctl.boards.serial.protocol import Frame, FrameDecoder, HelloReply

BRIDGE = Path(__file__).resolve().parents[2] / "hal" / "serial-bridge"
DOC = BRIDGE / "PROTOCOL.md"
FIRMWARE = BRIDGE / "firmware"

#: PROTOCOL.md's worked examples, by the names its "# example:" markers give them.
EXAMPLES: dict[str, str] = {
    "hello-request": "A5 5A 00 00 01 DC BD",
    "hello-reply": (
        "A5 5A 1C 00 81 01 04 02 0A 0C 00 EC 00 14 78 EC 88 13 32 00"
        " 70 72 63 74 6C 2D 61 76 72 2F 31 2E 30 48 8C"
    ),
    "exchange-request": "A5 5A 04 01 02 00 08 FF 0B 2A 1E",
    "exchange-reply": "A5 5A 0D 01 82 00 02 7A 02 00 02 AE 01 87 D6 12 00 00 E7 EA",
    "zero-request": "A5 5A 00 02 03 9A 9D",
    "zero-reply": "A5 5A 01 02 83 00 D2 DF",
    "exchange-3-request": "A5 5A 04 03 02 FF 0B 00 04 41 BD",
    "exchange-3-reply": "A5 5A 0D 03 82 00 02 80 02 00 02 AF 01 1A D7 13 00 00 64 23",
    "exchange-watchdog-request": "A5 5A 04 04 02 FF 0B 00 04 89 FC",
    "exchange-watchdog-reply": "A5 5A 0D 04 82 00 02 8C 02 00 02 B1 01 BA 5D 15 00 01 D7 F8",
    "set-watchdog-0-request": "A5 5A 02 05 04 00 00 35 0A",
    "set-watchdog-0-reply": "A5 5A 02 05 FF 04 04 AA E9",
    "set-watchdog-request": "A5 5A 02 06 04 64 00 69 38",
    "set-watchdog-reply": "A5 5A 02 06 84 64 00 52 62",
    "resync-stream": "5A A5 A5 5A FF A5 5A 00 00 01 DC BD",
    # version 2 (device pacing): the firmware's `make PROTOCOL=2` only, so far
    "pace-queue-request": "A5 5A 0A 10 05 00 00 00 08 00 08 FF 0B 00 04 7D 98",
    "pace-queue-reply": "A5 5A 04 10 85 02 00 3E 00 E0 F9",
    "pace-rows-request": "A5 5A 01 11 07 04 5F 34",
    "pace-rows-reply": "A5 5A 02 11 87 00 00 86 56",
    "pace-start-request": "A5 5A 04 12 06 0A 00 02 00 62 80",
    "pace-start-reply": "A5 5A 02 12 86 40 20 03 14",
}
#: the examples of version 2, which only the version 2 firmware speaks yet
PACED = frozenset(name for name in EXAMPLES if name.startswith("pace-"))

AVR_HELLO = HelloReply(
    version=1,
    ai_channels=4,
    ao_channels=2,
    ai_bits=10,
    ao_bits=12,
    ai_range_mv=(-5120, 5120),
    ao_range_mv=(-5000, 5000),
    watchdog_ms=50,
    device_id="prctl-avr/1.0",
)


def ex(name: str) -> bytes:
    return bytes.fromhex(EXAMPLES[name])


HELLO = ex("hello-request")
EXCHANGE = ex("exchange-request")


def only_frame(data: bytes) -> Frame:
    """The one frame `data` holds, with nothing left over."""
    decoder = FrameDecoder()
    [frame] = decoder.feed(data)
    assert decoder.pending == 0
    return frame


def ref_crc(data: bytes) -> int:
    """CRC-16/CCITT-FALSE bit by bit, straight from its definition."""
    crc = 0xFFFF
    for byte in data:
        crc ^= byte << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) if crc & 0x8000 else (crc << 1)
            crc &= 0xFFFF
    return crc


def ref_frame(seq: int, msg_type: int, payload: bytes) -> bytes:
    body = bytes((len(payload), seq, msg_type)) + payload
    return b"\xa5\x5a" + body + ref_crc(body).to_bytes(2, "big")


def flip_bit(wire: bytes, k: int, bit: int) -> bytes:
    """`wire` with one bit flipped somewhere after its sync bytes."""
    k %= len(wire) - 2  # damage after the sync, so it is not a different garbage case
    out = bytearray(wire)
    out[2 + k] ^= 1 << bit
    return bytes(out)


def drop_byte(wire: bytes, k: int) -> bytes:
    """`wire` with one byte lost."""
    k %= len(wire)
    return wire[:k] + wire[k + 1 :]
