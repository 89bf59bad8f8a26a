"""The loop's lateness: over time, and its histogram, with p99 and the overruns marked.

A tick counts as an overrun on the figure when it started a whole period or more late
(it missed its slot); the count the run itself reported is in the legend beside it.
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure
from numpy.typing import NDArray

from prctl.figures.canvas import new_figure
from prctl.figures.joints import TIME_LABEL
from prctl.records.reader import FloatArray, RunRecord

MS_PER_S = 1e3
HISTOGRAM_BINS = 50


def overrun_ticks(lateness: FloatArray, period: float) -> NDArray[np.intp]:
    """Indices of the ticks that started at least one period late."""
    return np.flatnonzero(lateness >= period)


def lateness_p99(record: RunRecord) -> float | None:
    """The run's reported p99 lateness (s), else the samples' own; None without either."""
    reported = record.value("timing.lateness_p99_s")
    if reported is not None:
        return float(reported)
    lateness = record.samples["lateness_s"]
    return float(np.percentile(lateness, 99)) if lateness.size else None


def timing_figure(record: RunRecord) -> Figure:
    fig, (over_time, histogram) = new_figure("Loop timing", rows=2)
    t = record.samples["t_s"]
    lateness = record.samples["lateness_s"]
    late_ms = lateness * MS_PER_S
    period = float(record.value("timing.period_s"))
    missed = overrun_ticks(lateness, period)
    overrun_label = f"overruns (≥ 1 period late): {missed.size} seen"
    reported = record.value("timing.overruns")
    if reported is not None:
        overrun_label += f", {reported} reported"

    over_time.plot(t, late_ms, "b-", lw=0.8, label="lateness")
    over_time.plot(t[missed], late_ms[missed], "rx", ms=8, label=overrun_label)
    histogram.hist(late_ms, bins=HISTOGRAM_BINS, color="tab:blue", label="ticks")
    histogram.plot([], [], "rx", label=overrun_label)
    p99 = lateness_p99(record)
    if p99 is not None:
        label = f"p99 {p99 * MS_PER_S:.3g} ms"
        over_time.axhline(p99 * MS_PER_S, color="tab:orange", ls="--", label=label)
        histogram.axvline(p99 * MS_PER_S, color="tab:orange", ls="--", label=label)
    over_time.set_title(f"lateness per tick (period {period * MS_PER_S:.3g} ms)")
    over_time.set_xlabel(TIME_LABEL)
    over_time.set_ylabel("lateness (ms)")
    histogram.set_title("lateness histogram")
    histogram.set_xlabel("lateness (ms)")
    histogram.set_yscale("log")
    histogram.set_ylabel("ticks (count, log scale)")
    for ax in (over_time, histogram):
        ax.grid(True)
        ax.legend(fontsize="small")
    return fig
