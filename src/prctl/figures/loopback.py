"""The D/A commands against the A/D channels wired back to them (ao0 → ai0, ao1 → ai2)."""

from __future__ import annotations

from matplotlib.figure import Figure

from prctl.figures.canvas import new_figure
from prctl.figures.joints import TIME_LABEL
from prctl.records.reader import RunRecord

#: (D/A column, its loop-back A/D column, joint, axis title); legends name the signal in
#: words, the channel numbers are in the title
PAIRS = (
    ("ao0_v", "ai0_v", "θ", "rotation: D/A 0 and its loop-back A/D 0"),
    ("ao1_v", "ai2_v", "xoa", "translation: D/A 1 and its loop-back A/D 2"),
)


def loopback_figure(record: RunRecord) -> Figure:
    fig, axes = new_figure("D/A commands vs loop-back", rows=2)
    t = record.samples["t_s"]
    for ax, (ao, ai, joint, title) in zip(axes, PAIRS, strict=True):
        ax.plot(t, record.samples[ao], "b-", drawstyle="steps-post", label=f"D/A command {joint}")
        ax.plot(t, record.samples[ai], "r.", ms=3, label=f"{joint} command read back")
        ax.set_title(title)
        ax.set_xlabel(TIME_LABEL)
        ax.set_ylabel("D/A volts (V)")
        ax.grid(True)
        ax.legend()
    return fig
