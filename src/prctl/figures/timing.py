"""The loop's lateness: over time, and its histogram, with p99 and the overruns marked.

A tick overran when its work ended a period or more after it was due (the runner's
definition: the next deadline had passed), so the period is drawn as the line a tick's
busy time must stay under. The record gives each tick's lateness and,
where the runner writes them, its read, compute and write times; their sum is the tick's
busy time, a lower bound on when it ended, so the figure may see fewer overruns than the
loop counted (the count the run reported is in the legend beside it).
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure
from numpy.typing import NDArray

from prctl.figures.canvas import new_figure
from prctl.figures.joints import TIME_LABEL
from prctl.records.reader import FloatArray, RunRecord
from prctl.records.schema import missing_as_none

MS_PER_S = 1e3
HISTOGRAM_BINS = 50
#: samples.csv columns (beyond the contract's ten) timing a tick's work
WORK_COLUMNS = ("read_s", "compute_s", "write_s")


def busy_time(samples: dict[str, FloatArray]) -> FloatArray:
    """Per tick: its lateness plus whatever of its work the record times (s)."""
    busy = samples["lateness_s"].copy()
    for column in WORK_COLUMNS:
        if column in samples:
            busy += np.nan_to_num(samples[column])
    return busy


def overrun_ticks(samples: dict[str, FloatArray], period: float) -> NDArray[np.intp]:
    """Indices of the ticks that were still busy when the next one was due."""
    return np.flatnonzero(busy_time(samples) >= period)


def lateness_p99(record: RunRecord) -> float | None:
    """The run's reported p99 lateness (s), else the samples' own; None without either."""
    reported = missing_as_none(lambda: record.meta["timing"]["lateness_p99_s"])
    if reported is not None:
        return float(reported)
    lateness = record.samples["lateness_s"]
    finite = lateness[np.isfinite(lateness)]
    return float(np.percentile(finite, 99)) if finite.size else None


def timing_figure(record: RunRecord) -> Figure:
    fig, (over_time, histogram) = new_figure("Loop timing", rows=2)
    t = record.samples["t_s"]
    late_ms = record.samples["lateness_s"] * MS_PER_S
    period = float(record.meta["timing"]["period_s"])
    missed = overrun_ticks(record.samples, period)
    overrun_label = f"overruns (busy ≥ 1 period): {missed.size} seen"
    reported = missing_as_none(lambda: record.meta["timing"]["overruns"])
    if reported is not None:
        overrun_label += f", {reported} reported"

    busy_ms = busy_time(record.samples) * MS_PER_S
    over_time.plot(t, late_ms, "b-", lw=0.8, label="lateness")
    if any(column in record.samples for column in WORK_COLUMNS):
        over_time.plot(t, busy_ms, "c-", lw=0.6, label="busy: lateness + read, compute, write")
    over_time.plot(t[missed], busy_ms[missed], "rx", ms=8, label=overrun_label)
    over_time.axhline(
        period * MS_PER_S,
        color="r",
        lw=1.0,
        label=f"period {period * MS_PER_S:.3g} ms: the deadline",
    )
    histogram.hist(late_ms[np.isfinite(late_ms)], bins=HISTOGRAM_BINS, label="ticks")
    histogram.plot([], [], "rx", label=overrun_label)
    p99 = lateness_p99(record)
    if p99 is not None:
        label = f"p99 {p99 * MS_PER_S:.3g} ms"
        over_time.axhline(p99 * MS_PER_S, color="tab:orange", ls="--", label=label)
        histogram.axvline(p99 * MS_PER_S, color="tab:orange", ls="--", label=label)
    over_time.set_title(f"lateness per tick (period {period * MS_PER_S:.3g} ms)")
    over_time.set_xlabel(TIME_LABEL)
    over_time.set_ylabel("time past the deadline (ms)")
    histogram.set_title("lateness histogram")
    histogram.set_xlabel("lateness (ms)")
    histogram.set_yscale("log")
    histogram.set_ylabel("ticks (count, log scale)")
    for ax in (over_time, histogram):
        ax.grid(True)
        ax.legend(fontsize="small")
    return fig
