"""Codes and volts, and device time: the arithmetic every message's fields need.

Apart from the messages because the emulator and the tests convert with it too, and
because the rounding rule (half up) is part of the protocol the firmware must match.
"""

from __future__ import annotations

import math

from prctl.boards.serial.protocol.framing import U32, bad_value, check_int


def volts_to_code(volts: float, *, bits: int = 12, lo_v: float = -5.0, hi_v: float = 5.0) -> int:
    """The nearest code, clamped to 0..2**bits-1; an exact half rounds up.

    Half-up rather than Python's half-even so that every implementation of the
    protocol (the firmware included) agrees on the tie 0 V -> 2048 at 12 bits.
    """
    if not math.isfinite(volts):
        raise bad_value(f"cannot convert {volts} V to a D/A code")
    full = (1 << bits) - 1
    x = (volts - lo_v) / (hi_v - lo_v) * full
    return math.floor(min(max(x, 0.0), float(full)) + 0.5)


def code_to_volts(code: int, *, bits: int = 12, lo_v: float = -5.0, hi_v: float = 5.0) -> float:
    full = (1 << bits) - 1
    check_int(f"{bits}-bit code", code, 0, full)
    return lo_v + code * (hi_v - lo_v) / full


def elapsed_us(earlier: int, later: int) -> int:
    """Microseconds from one device timestamp to a later one, across the 2**32 wrap."""
    return (later - earlier) & U32
