"""The fixed-rate loop: absolute deadlines, lateness measured, overruns counted.

Tick k is due at t0 + k·period on the clock. After a tick that overran its period the
loop runs the period it is in at once (late, but less than a period) and skips the ones
already gone: it never bursts to catch up, so the table stays on the clock's time line.
It gives up after `max_overruns_in_row` overruns in a row, or when a tick starts more
than a whole period late (the process lost the CPU, or the clock jumped).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

from prctl.clock import Clock
from prctl.errors import SafetyError


class Tick(Protocol):
    def __call__(self, k: int, t: float, lateness: float) -> None:
        """Run period k, started at `t` seconds after tick 0 was due, `lateness` after k was."""
        ...


class FixedRateLoop:
    """Runs ticks 0..n−1 at `period` on `clock`; counts overruns and skipped periods."""

    def __init__(self, clock: Clock, period: float, max_overruns_in_row: int) -> None:
        self.clock = clock
        self.period = period
        self.max_overruns_in_row = max_overruns_in_row
        self.ticks_run = 0
        self.overruns = 0
        self.overruns_in_row = 0
        self.skipped = 0
        #: clock time tick 0 was due
        self.t0: float | None = None

    def run(self, ticks: int, tick: Tick, should_stop: Callable[[], bool]) -> bool:
        """True when every period ran to the end, False when `should_stop` ended it first.

        Raises `SafetyError` when the loop cannot keep its period; whatever `tick`
        raises passes through. Either way the caller zeroes the outputs.
        """
        clock, period = self.clock, self.period
        # One period of lead, so that setting up does not make tick 0 late.
        t0 = self.t0 = clock.now() + period
        k = 0
        deadline = t0
        while k < ticks:
            if should_stop():
                return False
            clock.sleep_until(deadline)
            start = clock.now()
            lateness = start - deadline
            if lateness > period:
                raise SafetyError(
                    f"tick {k} started {lateness * 1e3:.1f} ms late, more than a whole "
                    f"{period * 1e3:g} ms period: the loop lost real time"
                )
            tick(k, start - t0, lateness)
            self.ticks_run += 1
            behind = clock.now() - (deadline + period)
            skip = 0
            if behind > 0:
                self.overruns += 1
                self.overruns_in_row += 1
                if self.overruns_in_row >= self.max_overruns_in_row:
                    raise SafetyError(
                        f"{self.overruns_in_row} overruns in a row (the last at tick {k}): "
                        f"the loop cannot keep its {period * 1e3:g} ms period"
                    )
                skip = int(behind // period)
                self.skipped += skip
            else:
                self.overruns_in_row = 0
            k += 1 + skip
            deadline = t0 + k * period
        return True
