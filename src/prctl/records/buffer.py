"""The samples of a move, preallocated: the loop fills rows, a writer thread reads them.

The loop writes row `count` completely and only then increments `count` (one int
store, atomic under the GIL), so any other thread may read rows below `count` at any
time without a lock.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from prctl.records.schema import SAMPLE_COLUMNS

#: samples.csv columns: docs/design.md §9's ten first, then the loop's own
COLUMNS = (
    *SAMPLE_COLUMNS,
    "k",
    "phase",
    "theta_sp_rad",
    "xoa_sp_m",
    "u_theta_v",
    "u_xoa_v",
    "read_s",
    "compute_s",
    "write_s",
)
(
    T,
    LATENESS,
    AI0,
    AI1,
    AI2,
    AI3,
    AO0,
    AO1,
    THETA,
    XOA,
    K,
    PHASE,
    THETA_SP,
    XOA_SP,
    U_THETA,
    U_XOA,
    READ,
    COMPUTE,
    WRITE,
) = range(len(COLUMNS))


class SampleBuffer:
    """`capacity` rows of `COLUMNS`, NaN until written (NaN outputs: nothing was written)."""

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
