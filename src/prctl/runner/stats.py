"""Timing figures of a run from its samples: lateness and I/O time percentiles."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from prctl.records.schema import Column

FIGURES = (
    ("lateness", Column.lateness_s),
    ("read", Column.read_s),
    ("compute", Column.compute_s),
    ("write", Column.write_s),
)


def percentiles(values: NDArray[np.float64]) -> tuple[float | None, float | None, float | None]:
    """p50, p99 and max of the finite values (None when there are none)."""
    finite = values[np.isfinite(values)]
    if finite.size == 0:
        return None, None, None
    p50, p99 = np.percentile(finite, [50, 99])
    return float(p50), float(p99), float(finite.max())


def timing_figures(rows: NDArray[np.float64]) -> dict[str, Any]:
    """`lateness_p50_s`, `lateness_p99_s`, `lateness_max_s` and the same for read/compute/write."""
    figures: dict[str, Any] = {}
    for name, column in FIGURES:
        p50, p99, peak = percentiles(rows[:, column])
        figures[f"{name}_p50_s"] = p50
        figures[f"{name}_p99_s"] = p99
        figures[f"{name}_max_s"] = peak
    return figures
