"""Both joints against time: planned (table.csv) and measured (samples.csv)."""

from __future__ import annotations

from matplotlib.figure import Figure

from prctl.figures.canvas import new_figure
from prctl.records.reader import RunRecord

#: (column, axis title, y label) per joint
JOINTS = (
    ("theta_rad", "rotation θ", "θ (rad)"),
    ("xoa_m", "translation xoa", "xoa (m)"),
)
TIME_LABEL = "time (s)"


def joints_figure(record: RunRecord) -> Figure:
    fig, axes = new_figure("Joints: planned vs measured", rows=2)
    for ax, (column, title, ylabel) in zip(axes, JOINTS, strict=True):
        ax.plot(record.table["t_s"], record.table[column], "r.", ms=3, label="planned (table)")
        ax.plot(record.samples["t_s"], record.samples[column], "b-", label="measured (samples)")
        ax.set_title(title)
        ax.set_xlabel(TIME_LABEL)
        ax.set_ylabel(ylabel)
        ax.grid(True)
        ax.legend()
    return fig
