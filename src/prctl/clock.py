"""Clocks the control loop and the simulated board share.

The loop paces itself on a clock; the simulated board integrates its plant up to that
clock's present. With `VirtualClock` nothing sleeps, so a move runs as fast as the CPU
allows through exactly the same code path as in real time.
"""

from __future__ import annotations

import time
from typing import Protocol


class Clock(Protocol):
    def now(self) -> float:
        """Seconds on a monotonic time line."""
        ...

    def sleep_until(self, t: float) -> None:
        """Return at (or as soon as possible after) time `t`."""
        ...


class MonotonicClock:
    """The real clock: sleeps to just before the deadline, then spins the rest.

    `time.sleep` overshoots by the timer slack plus scheduling latency; spinning the
    last `spin_s` keeps the wake-up error to microseconds at the cost of a little CPU.
    """

    def __init__(self, spin_s: float = 0.0003) -> None:
        self.spin_s = spin_s

    def now(self) -> float:
        return time.monotonic()

    def sleep_until(self, t: float) -> None:
        remaining = t - time.monotonic()
        if remaining > self.spin_s:
            time.sleep(remaining - self.spin_s)
        while time.monotonic() < t:
            pass


class VirtualClock:
    """Simulated time: sleeping just moves the time line forward."""

    def __init__(self, start: float = 0.0) -> None:
        self._t = start

    def now(self) -> float:
        return self._t

    def sleep_until(self, t: float) -> None:
        if t > self._t:
            self._t = t
