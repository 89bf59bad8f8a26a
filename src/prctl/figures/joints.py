"""Both joints against time: planned (table.csv), measured (samples.csv) and, for
`prctl compare`, simulated from the same D/A volts.

Beside each joint its tracking error (measured − planned) has an axis of its own: at
the scale of the stroke a millimetre's lag is invisible. The plan is held at its last
value through the settle, as the loop holds its set point there, so the error after the
move/settle boundary (marked) is how far the joint is from where it should have ended.
"""

from __future__ import annotations

import textwrap
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from prctl.figures.canvas import new_figure
from prctl.records.reader import FloatArray, RunRecord
from prctl.records.schema import PHASES, RunStatus

#: (column, axis title, y label) per joint
JOINTS = (
    ("theta_rad", "rotation θ", "θ (rad)"),
    ("xoa_m", "translation xoa", "xoa (m)"),
)
TIME_LABEL = "time (s)"
#: characters of a title line that fit the figure's width
TITLE_WIDTH = 80
SETTLE = PHASES[1]


@dataclass(frozen=True)
class Simulated:
    """Joint paths from a simulation, by the same column names as the record."""

    label: str
    t: FloatArray
    joints: Mapping[str, FloatArray]


def settle_start(record: RunRecord) -> float | None:
    """When the settle began (its first tick's time); None for a run stopped before it."""
    phases = record.labels.get("phase")
    if phases is None:
        return None
    settling = np.flatnonzero(phases == SETTLE)
    return float(record.samples["t_s"][settling[0]]) if settling.size else None


def joints_title(record: RunRecord, simulated: Simulated | None) -> str:
    title = "Joints: planned vs measured"
    if simulated is not None:
        title += f" vs simulated ({simulated.label})"
    status = record.meta["status"]
    if status is not RunStatus.COMPLETED:
        title += "\n" + textwrap.fill(
            f"{status.value.upper()}: {record.meta['reason']}", TITLE_WIDTH
        )
    return title


def planned_at(record: RunRecord, column: str, t: FloatArray) -> FloatArray:
    """The plan at times `t`, held at its last value after the table ends."""
    return np.interp(t, record.table["t_s"], record.table[column])


def _mark_settle(axes: Sequence[Axes], at: float | None) -> None:
    if at is None:
        return
    for ax in axes:
        ax.axvline(at, color="0.4", ls=":", label=f"move ends, settle begins ({at:.3g} s)")


def joints_figure(
    record: RunRecord,
    simulated: Simulated | None = None,
    notes: Mapping[str, str] | None = None,
) -> Figure:
    """Joints and their tracking errors; `notes` (by column) go under the joint's title."""
    fig, axes = new_figure(joints_title(record, simulated), rows=2, cols=2)
    settle = settle_start(record)
    t = record.samples["t_s"]
    for row, (column, axis_title, ylabel) in enumerate(JOINTS):
        joint, error = axes[2 * row], axes[2 * row + 1]
        joint.plot(record.table["t_s"], record.table[column], "r.", ms=3, label="planned (table)")
        joint.plot(t, record.samples[column], "b-", label="measured (samples)")
        error.plot(
            t,
            record.samples[column] - planned_at(record, column, t),
            "b-",
            label="measured − planned",
        )
        if simulated is not None:
            label = f"simulated ({simulated.label})"
            joint.plot(simulated.t, simulated.joints[column], "g--", label=label)
            error.plot(
                simulated.t,
                simulated.joints[column] - planned_at(record, column, simulated.t),
                "g--",
                label=f"{label} − planned",
            )
        _mark_settle((joint, error), settle)
        if notes is not None and column in notes:
            joint.set_title(f"{axis_title}\n{notes[column]}", fontsize="small")
        else:
            joint.set_title(axis_title)
        joint.set_ylabel(ylabel)
        error.set_title(f"{axis_title}: tracking error")
        error.set_ylabel(ylabel.replace(" (", " error ("))
        error.axhline(0.0, color="0.6", lw=0.6)
        for ax in (joint, error):
            ax.set_xlabel(TIME_LABEL)
            ax.grid(True)
            ax.legend(fontsize="small")
    return fig
