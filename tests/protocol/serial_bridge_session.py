"""Scripted sessions with the serial:// backend, for test_serialbridge*.py.

The port is a scripted double (serial_port_double.py) that fails on any write other
than the one expected next and on bytes left over. The worked session of PROTOCOL.md
is the script wherever it fits (an ATmega328P bridge); other frames come from the
tests' own encoder here. Volts are worked out from PROTOCOL.md's scaling formula. The
`opened` fixture (a board opened on OPEN) is in conftest.py.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from prctl.boards.registry import parse_board_url
from prctl.boards.serial.board import connect
from prctl.boards.serial.link import Link
from prctl.boards.serial.options import parse_serial_options
from prctl.config import RigConfig, load_rig, validate_rig
from tests.protocol.serial_examples import ex, ref_frame
from tests.protocol.serial_port_double import ScriptedPort, VirtualTime

NAME = "serial:///dev/fake"
#: the URL of the scripted sessions: a given timeout, so no round-trip probes at open
GIVEN = NAME + "?timeout=3ms"
HELLO, EXCHANGE, ZERO, SET_WATCHDOG = 0x01, 0x02, 0x03, 0x04


def rig_with(**daq: Any) -> RigConfig:
    """The prototype rig with `[daq]` entries replaced (the AVR bridge has a 10-bit A/D)."""
    raw = load_rig("prototype").raw
    return validate_rig({**raw, "daq": {**raw["daq"], **daq}}, "test")


AVR_RIG = rig_with(ai_bits=10)


def avr_volts(code: int) -> float:
    """PROTOCOL.md: volts = min + code·(max − min)/(2**bits − 1), 10-bit, ±5.12 V."""
    return -5.12 + code * 10.24 / 1023


def exchange(seq: int, ao: tuple[int, int]) -> bytes:
    return ref_frame(seq, EXCHANGE, b"".join(c.to_bytes(2, "little") for c in ao))


def exchange_reply(seq: int, ai: tuple[int, ...], status: int = 0, t_us: int = 1000) -> bytes:
    payload = b"".join(c.to_bytes(2, "little") for c in ai) + t_us.to_bytes(4, "little")
    return ref_frame(seq, EXCHANGE | 0x80, payload + bytes((status,)))


def zero(seq: int) -> bytes:
    return ref_frame(seq, ZERO, b"")


def zero_reply(seq: int, status: int = 0) -> bytes:
    return ref_frame(seq, ZERO | 0x80, bytes((status,)))


def set_watchdog(seq: int, ms: int) -> bytes:
    return ref_frame(seq, SET_WATCHDOG, ms.to_bytes(2, "little"))


def set_watchdog_reply(seq: int, ms: int) -> bytes:
    return ref_frame(seq, SET_WATCHDOG | 0x80, ms.to_bytes(2, "little"))


#: Opening an ATmega328P bridge: HELLO, SET_WATCHDOG 50 ms, ZERO (seq 0..2).
OPEN: list[tuple[bytes, bytes]] = [
    (ex("hello-request"), ex("hello-reply")),
    (set_watchdog(1, 50), set_watchdog_reply(1, 50)),
    (ex("zero-request"), ex("zero-reply")),
]
AT_REST = (2048, 2048)
SOME_AI = (512, 634, 512, 430)


class Rig:
    """A board opened on a scripted port; `then` adds the steps after opening."""

    def __init__(
        self,
        script: list[tuple[bytes, bytes]],
        rig: RigConfig = AVR_RIG,
        url: str = GIVEN,
        port: Callable[[list[tuple[bytes, bytes]], VirtualTime], ScriptedPort] = ScriptedPort,
    ) -> None:
        self.time = VirtualTime()
        self.port = port(script, self.time)
        options = parse_serial_options(parse_board_url(url), rig)
        self.board = connect(Link(self.port, NAME, self.time.now), rig, options)


def add(rig: Rig, *steps: tuple[bytes, bytes]) -> None:
    rig.port._script.extend(steps)
