"""The tip's and the picture point's paths in the base XY plane, with the camera point.

Tip: X = xoa + l1 cos θ, Y = l1 sin θ (docs/design.md §2); the picture point is the tip
plus the target (x, y) in the picture's non-rotating frame, so the move should end it on
(x_c, 0), the camera point: its target. The measured picture point's start and end are
marked and an arrow gives its direction of travel, since a path alone does not say which
end it began at.
"""

from __future__ import annotations

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from prctl.config import Geometry
from prctl.figures.canvas import new_figure
from prctl.plan.planner import tip
from prctl.records.reader import FloatArray, RunRecord


def _direction(ax: Axes, x: FloatArray, y: FloatArray) -> None:
    """An arrow along the path, from its middle point to the next one that is distinct."""
    middle = x.size // 2
    for later in range(middle + 1, x.size):
        if (x[later], y[later]) != (x[middle], y[middle]):
            ax.annotate(
                "",
                xy=(float(x[later]), float(y[later])),
                xytext=(float(x[middle]), float(y[middle])),
                arrowprops={"arrowstyle": "-|>", "color": "b", "mutation_scale": 18},
            )
            ax.plot([], [], "b", marker=r"$\rightarrow$", ls="", ms=12, label="direction of travel")
            return


def path_figure(record: RunRecord, geometry: Geometry) -> Figure:
    fig, (ax,) = new_figure("Paths in the XY plane")
    x = float(record.meta["target"]["x_m"])
    y = float(record.meta["target"]["y_m"])
    for joints, which, style in (
        (record.table, "planned (table)", "--"),
        (record.samples, "measured (samples)", "-"),
    ):
        tip_x, tip_y = tip(geometry, joints["theta_rad"], joints["xoa_m"])
        ax.plot(tip_x, tip_y, "g" + style, label=f"tip, {which}")
        ax.plot(tip_x + x, tip_y + y, "b" + style, label=f"picture point, {which}")
    tip_x, tip_y = tip(geometry, record.samples["theta_rad"], record.samples["xoa_m"])
    read = np.isfinite(tip_x) & np.isfinite(tip_y)  # a failed reading is NaN
    picture_x, picture_y = tip_x[read] + x, tip_y[read] + y
    ax.plot(picture_x[:1], picture_y[:1], "bo", ms=8, mfc="none", label="start (measured)")
    ax.plot(picture_x[-1:], picture_y[-1:], "bs", ms=8, label="end (measured)")
    _direction(ax, picture_x, picture_y)
    ax.plot(
        [geometry.x_camera],
        [0.0],
        "k+",
        ms=14,
        mew=2,
        label=f"target: camera ({geometry.x_camera:.4g}, 0)",
    )
    ax.set_xlabel("X (m)")
    ax.set_ylabel("Y (m)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True)
    ax.legend(fontsize="small")
    return fig
