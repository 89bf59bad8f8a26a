"""The samples of a move, preallocated: the loop fills rows, a writer thread reads them.

The loop writes row `count` completely and only then increments `count` (one int
store, atomic under the GIL), so any other thread may read rows below `count` at any
time without a lock.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from prctl.records.schema import COLUMNS


class SampleBuffer:
    """`capacity` rows of `COLUMNS`, indexed by `Column`, NaN until written (NaN outputs:
    nothing was written)."""

    def __init__(self, capacity: int) -> None:
        self.data: NDArray[np.float64] = np.full((capacity, len(COLUMNS)), np.nan)
        self.count = 0

    def next_row(self) -> NDArray[np.float64]:
        row: NDArray[np.float64] = self.data[self.count]
        return row

    def publish(self) -> None:
        self.count += 1

    def rows(self) -> NDArray[np.float64]:
        return self.data[: self.count]
