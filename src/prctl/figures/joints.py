"""Both joints against time: planned (table.csv), measured (samples.csv) and, for
`prctl compare`, simulated from the same D/A volts."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from matplotlib.figure import Figure

from prctl.figures.canvas import new_figure
from prctl.records.reader import FloatArray, RunRecord

#: (column, axis title, y label) per joint
JOINTS = (
    ("theta_rad", "rotation θ", "θ (rad)"),
    ("xoa_m", "translation xoa", "xoa (m)"),
)
TIME_LABEL = "time (s)"


@dataclass(frozen=True)
class Simulated:
    """Joint paths from a simulation, by the same column names as the record."""

    label: str
    t: FloatArray
    joints: Mapping[str, FloatArray]


def joints_figure(record: RunRecord, simulated: Simulated | None = None) -> Figure:
    title = "Joints: planned vs measured"
    if simulated is not None:
        title += f" vs simulated ({simulated.label})"
    fig, axes = new_figure(title, rows=2)
    for ax, (column, axis_title, ylabel) in zip(axes, JOINTS, strict=True):
        ax.plot(record.table["t_s"], record.table[column], "r.", ms=3, label="planned (table)")
        ax.plot(record.samples["t_s"], record.samples[column], "b-", label="measured (samples)")
        if simulated is not None:
            ax.plot(
                simulated.t,
                simulated.joints[column],
                "g--",
                label=f"simulated ({simulated.label})",
            )
        ax.set_title(axis_title)
        ax.set_xlabel(TIME_LABEL)
        ax.set_ylabel(ylabel)
        ax.grid(True)
        ax.legend()
    return fig
