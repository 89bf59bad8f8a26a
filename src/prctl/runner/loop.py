"""The fixed-rate loop: absolute deadlines, lateness measured, overruns counted.

Tick k is due at t0 + k·period on the clock. After a tick that overran its period the
loop runs the period it is in at once (late, but less than a period) and skips the ones
already gone: it never bursts to catch up, so the table stays on the clock's time line.
A wake-up more than a whole period late (a busy machine took the CPU) is treated the
same way: the gone periods are skipped and it counts as an overrun, because on an
ordinary lab PC such a wake-up is weather, not a fault. The loop gives up only after
`max_overruns_in_row` overruns in a row, or when no tick has started for longer than
`max_gap` (the process was stopped, the machine hung, the clock jumped): by then the
outputs have been held for too long to trust the move.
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

    def __init__(
        self, clock: Clock, period: float, max_overruns_in_row: int, max_gap: float
    ) -> None:
        self.clock = clock
        self.period = period
        self.max_overruns_in_row = max_overruns_in_row
        self.max_gap = max_gap
        self.ticks_run = 0
        self.overruns = 0
        self.overruns_in_row = 0
        self.skipped = 0
        #: the latest any wake-up was, the skipped and the fatal ones included (the
        #: samples hold only the ticks that ran)
        self.lateness_max: float | None = None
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
        # The gap is measured between tick starts; before tick 0, from the loop's start.
        last_start = t0 - period
        k = 0
        deadline = t0
        while k < ticks:
            if should_stop():
                return False
            clock.sleep_until(deadline)
            start = clock.now()
            lateness = start - deadline
            if self.lateness_max is None or lateness > self.lateness_max:
                self.lateness_max = lateness
            gap = start - last_start
            if gap > self.max_gap:
                raise SafetyError(
                    f"no tick ran for {gap * 1e3:.1f} ms (tick {k} started "
                    f"{lateness * 1e3:.1f} ms late), more than control.max_gap "
                    f"{self.max_gap * 1e3:g} ms: the process was stopped or the machine hung"
                )
            if lateness > period:
                gone = int(lateness // period)
                self._overrun(k, gone, f"tick {k} started {lateness * 1e3:.1f} ms late")
                k += gone
                deadline = t0 + k * period
                continue
            last_start = start
            tick(k, start - t0, lateness)
            self.ticks_run += 1
            behind = clock.now() - (deadline + period)
            skip = 0
            if behind > 0:
                skip = int(behind // period)
                self._overrun(k, skip, f"tick {k} overran")
            else:
                self.overruns_in_row = 0
            k += 1 + skip
            deadline = t0 + k * period
        return True

    def _overrun(self, k: int, skip: int, what: str) -> None:
        """Count an overrun and the periods it skips; raise after too many in a row."""
        self.overruns += 1
        self.overruns_in_row += 1
        self.skipped += skip
        if self.overruns_in_row >= self.max_overruns_in_row:
            raise SafetyError(
                f"{self.overruns_in_row} overruns in a row (the last at tick {k}: {what}): "
                f"the loop cannot keep its {self.period * 1e3:g} ms period"
            )
