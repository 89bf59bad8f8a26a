"""The tip's and the picture point's paths in the base XY plane, with the camera point.

Tip: X = xoa + l1 cos θ, Y = l1 sin θ (SPEC.md §2); the picture point is the tip plus the
target (x, y) in the picture's non-rotating frame, so the move should end it on (x_c, 0).
"""

from __future__ import annotations

from matplotlib.figure import Figure

from prctl.config import Geometry
from prctl.figures.canvas import new_figure
from prctl.plan.planner import tip
from prctl.records.reader import RunRecord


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
    ax.plot(
        [geometry.x_camera], [0.0], "k+", ms=14, mew=2, label=f"camera ({geometry.x_camera:.4g}, 0)"
    )
    ax.set_xlabel("X (m)")
    ax.set_ylabel("Y (m)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True)
    ax.legend(fontsize="small")
    return fig
