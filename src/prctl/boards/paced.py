"""Paced playback: the board plays a whole D/A table on its own clock while the host polls.

The table is computed before a move starts, so nothing needs the host to hand each
sample to the D/A on time; a board with an output pacer (an MCC device's AO scan, the
simulator) plays it sample by sample on its crystal and scans the four A/D channels on
the same clock, and the host only polls for the rows that arrived, checks them and stops
the scan when something is wrong. A stalled host then changes nothing in what the board
plays. A board says whether it can (`Board.pacing_refusal`) before anything moves.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from prctl.errors import BoardError


@dataclass(frozen=True)
class PacedRows:
    """Rows the board recorded since the last poll, on the board's own sample clock."""

    #: sample index of the first row (0 = the table's first sample)
    first_index: int
    #: shape (n, 4): A/D volts, channels 0..3, at each sample
    inputs: NDArray[np.float64]
    #: shape (n, 2): the D/A volts the board played at each sample
    outputs: NDArray[np.float64]

    def __len__(self) -> int:
        return int(self.inputs.shape[0])


def no_rows(first_index: int) -> PacedRows:
    """A poll that found nothing new (the next row will be `first_index`)."""
    return PacedRows(first_index, np.empty((0, 4)), np.empty((0, 2)))


class PacedPlayback(Protocol):
    """A table playing on the board's clock, from `Board.start_paced` until `stop`."""

    #: the rate the board actually set (Hz)
    rate_hz: float

    def poll(self) -> PacedRows:
        """The 0..n rows recorded since the last poll; `BoardError` on a board fault (the
        caller then calls `stop`)."""
        ...

    @property
    def finished(self) -> bool:
        """The board has played the whole table (its 0 V tail included) and every row of
        it has been returned by `poll`."""
        ...

    def stop(self) -> None:
        """Stop the scan and drive the outputs to 0 V at once; idempotent. Raises
        `BoardError` when the 0 V write failed (the caller retries as for `zero`)."""
        ...


#: what a board that cannot pace says (the `BoardBase` default)
NO_PACER = "prctl cannot pace this board: its backend plays one sample per host call"


def check_table(table_v: NDArray[np.float64]) -> None:
    """Refuse a table no board should play: not (n, 2), not finite, or not ending at 0 V
    (a board left alone after a finite scan holds its last sample)."""
    if table_v.ndim != 2 or table_v.shape[1] != 2 or table_v.shape[0] < 1:
        raise BoardError(f"a paced table is (n, 2) D/A volts, got shape {table_v.shape}")
    if not np.all(np.isfinite(table_v)):
        raise BoardError("a paced table must hold finite volts only")
    if np.any(table_v[-1] != 0.0):
        raise BoardError("a paced table must end with at least one 0 V sample")
