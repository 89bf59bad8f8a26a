"""The simulated board's paced playback: the table played on the board's own sample clock.

Sample i is due at t0 + i·period on the board's clock. Nothing runs in the background:
each call (`poll`, `stop`, any board call while the table plays) first plays every
sample already due, in order, the plant advancing one period per sample on that
sample's D/A pair (`PacedSampler.play_sample`). What the board plays therefore depends
on the sample index alone: a host that polls late, or not at all for a while, gets the
same rows, later. A fault that fails a sample (the A/D, the D/A) halts the scan there,
as a real board's scan error does; its rows up to that sample are still returned, the
error with the next poll.
"""

from __future__ import annotations

import math
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from prctl.boards.base import Inputs
from prctl.boards.paced import PacedRows
from prctl.clock import Clock
from prctl.errors import BoardError


class PacedSampler(Protocol):
    """What the playback asks of the simulated board it plays on."""

    def play_sample(self, at: float, advance_s: float, out: tuple[float, float]) -> Inputs:
        """The plant run `advance_s` on the held outputs up to board time `at`, the faults
        due by `at` acted, the four A/D channels scanned, then the D/A set to `out`."""
        ...

    def poll_call(self) -> None:
        """A host call to the board (closed board refused, faults on every call act)."""
        ...

    def write_zero(self) -> None:
        """0 V on both D/A outputs, as any D/A write (a due `ao-error` fails it)."""
        ...


class SimPlayback:
    """A table playing on a `SimBoard` (see the module's docstring)."""

    def __init__(
        self,
        board: PacedSampler,
        clock: Clock,
        table_v: NDArray[np.float64],
        period_s: float,
        t0: float,
    ) -> None:
        self.rate_hz = 1.0 / period_s
        self._board = board
        self._clock = clock
        self._table = table_v
        self._period = period_s
        self._t0 = t0
        #: the next sample to play, and the first not yet returned by `poll`
        self._next = 0
        self._returned = 0
        self._inputs: list[Inputs] = []
        self._error: BoardError | None = None
        self._halted = False

    @property
    def playing(self) -> bool:
        """The scan runs: started, not halted, samples left (after playing those due)."""
        self._catch_up()
        return not self._halted and self._next < len(self._table)

    @property
    def finished(self) -> bool:
        return self._next >= len(self._table) and self._returned == self._next

    def poll(self) -> PacedRows:
        self._board.poll_call()
        self._catch_up()
        first = self._returned
        if first == self._next and self._error is not None:
            raise self._error
        inputs = np.array(self._inputs, dtype=np.float64).reshape(-1, 4)
        self._inputs.clear()
        self._returned = self._next
        return PacedRows(first, inputs, self._table[first : self._next].copy())

    def stop(self) -> None:
        """Halt the scan where the board's clock is (the samples due are played), then
        0 V; a second call writes 0 V again."""
        self._catch_up()
        self._halted = True
        self._board.write_zero()

    def _catch_up(self) -> None:
        if self._halted:
            return
        due = math.floor((self._clock.now() - self._t0) / self._period) + 1
        due = min(due, len(self._table))
        while self._next < due:
            i = self._next
            advance = 0.0 if i == 0 else self._period
            at = self._t0 + i * self._period
            out = (float(self._table[i, 0]), float(self._table[i, 1]))
            try:
                self._inputs.append(self._board.play_sample(at, advance, out))
            except BoardError as exc:
                self._error = exc
                self._halted = True
                return
            self._next = i + 1
