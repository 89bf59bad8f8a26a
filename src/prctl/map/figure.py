"""The map's figures: the picture point's plane coloured by how each set point landed.

Per mode, `map-MODE.png`: each reachable set point coloured by its landing error, per
unit (the worse of x and y, as a run's record reports it) and in A/D counts (the worse
joint: the pots' own resolution, against which the rig's tolerance is set); the points
where an axis stuck on the way marked ×, aborted moves ▲, unreachable points grey, the
reach boundary drawn and the rig's default set point (the thesis's) starred. With
perturbed plants, `robustness-MODE.png`: the share of them that land, and how far apart
their landings are (µm).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.colors import LogNorm

from prctl.config import RigConfig
from prctl.figures.canvas import new_figure, save_png
from prctl.map.report import Row
from prctl.map.workspace import reach_boundary
from prctl.records.schema import Mode

#: SI metres per unit of the figures' axes
LENGTH_UNITS = {"in": 0.0254, "mm": 1e-3}
#: below these a landing is drawn at the colour scale's floor (log scale: 0 has no place)
FLOOR_PU = 1e-4
FLOOR_COUNTS = 0.1
FLOOR_UM = 0.1
#: per-unit errors beyond this share one colour (near x = 0 or y = 0 they grow without
#: bound while the landing is as good as elsewhere: the counts panel shows it)
CEILING_PERCENT = 100.0


def _plane(ax: Axes, rig: RigConfig, rows: list[Row], unit: str, size: float) -> None:
    """What every panel shows: reach boundary, unreachable, stuck and aborted points, the
    default set point, axes in `unit`."""
    per = LENGTH_UNITS[unit]
    bx, by = reach_boundary(rig)
    ax.plot(bx / per, by / per, color="black", linewidth=1.0, label="reach boundary")
    gone = [r for r in rows if r["status"] == "unreachable"]
    if gone:
        ax.scatter(
            [float(r["x_m"]) / per for r in gone],  # type: ignore[arg-type]
            [float(r["y_m"]) / per for r in gone],  # type: ignore[arg-type]
            s=size / 4,
            color="0.8",
            marker=".",
            label="unreachable",
        )
    for key, marker, color, label in (
        ("stuck", "x", "black", "an axis stuck"),
        ("aborted", "^", "red", "aborted (safety)"),
    ):
        marked = [r for r in rows if (r["stuck"] is True if key == "stuck" else r["status"] == key)]
        if marked:
            ax.scatter(
                [float(r["x_m"]) / per for r in marked],  # type: ignore[arg-type]
                [float(r["y_m"]) / per for r in marked],  # type: ignore[arg-type]
                s=size / 2,
                marker=marker,
                color=color,
                facecolors="none" if marker == "^" else None,
                linewidths=0.8,
                label=label,
            )
    if rig.move is not None:
        ax.scatter(
            [rig.move.x / per],
            [rig.move.y / per],
            s=160,
            marker="*",
            color="gold",
            edgecolors="black",
            zorder=5,
            label="default set point",
        )
    ax.set_xlabel(f"set point x ({unit})")
    ax.set_ylabel(f"set point y ({unit})")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, linewidth=0.3)


@dataclass(frozen=True)
class Panel:
    """One panel: a value per reachable set point, coloured on a log scale from `floor`
    (None: a share, from 0 to 1), values above `ceiling` sharing its colour."""

    values: list[float]
    title: str
    label: str
    floor: float | None
    cmap: str
    ceiling: float | None = None


def _coloured(ax: Axes, rows: list[Row], panel: Panel, unit: str, size: float) -> None:
    per = LENGTH_UNITS[unit]
    x = np.array([float(r["x_m"]) for r in rows]) / per  # type: ignore[arg-type]
    y = np.array([float(r["y_m"]) for r in rows]) / per  # type: ignore[arg-type]
    v = np.array(panel.values)
    floor, cmap = panel.floor, panel.cmap
    if floor is None:
        art = ax.scatter(x, y, c=v, s=size, marker="s", cmap=cmap, vmin=0.0, vmax=1.0)
    else:
        v = np.maximum(v, floor)
        top = max(float(v.max()), floor * 10)
        top = top if panel.ceiling is None else min(top, panel.ceiling)
        norm = LogNorm(vmin=floor, vmax=top)
        art = ax.scatter(x, y, c=np.minimum(v, top), s=size, marker="s", cmap=cmap, norm=norm)
    ax.figure.colorbar(art, ax=ax, label=panel.label, shrink=0.8)
    ax.set_title(panel.title, fontsize=10)


def _two_panels(
    title: str, rig: RigConfig, rows: list[Row], panels: tuple[Panel, Panel], unit: str, path: Path
) -> Path:
    """The figure: `panels` side by side over the set points' plane, one legend below."""
    fig, axes = new_figure(title, 1, 2)
    size = _marker_size(rows)
    done = [r for r in rows if r["status"] != "unreachable"]
    for ax, panel in zip(axes, panels, strict=True):
        _coloured(ax, done, panel, unit, size)
        _plane(ax, rig, rows, unit, size)
    _legend(axes[0])
    return save_png(fig, path)


def _legend(ax: Axes) -> None:
    """One legend for the figure, below its panels (the marks are the same on each)."""
    handles, labels = ax.get_legend_handles_labels()
    ax.figure.legend(handles, labels, loc="outside lower center", ncol=len(labels), fontsize=8)


def _marker_size(rows: list[Row]) -> float:
    return float(np.clip(9000.0 / max(len(rows), 1), 2.0, 200.0))


def map_figure(
    rig: RigConfig, mode: Mode, rows: list[Row], unit: str, tolerance: float, path: Path
) -> Path:
    """`rows`: this mode's; `tolerance`: the rig's, in A/D counts (the smaller joint's)."""
    done = [r for r in rows if r["status"] != "unreachable"]
    per_unit = [
        max(abs(float(e)) for e in (r["error_x_pu"], r["error_y_pu"], 0.0) if e is not None)  # type: ignore[arg-type]
        for r in done
    ]
    counts = [max(abs(float(r["theta_counts"])), abs(float(r["xoa_counts"]))) for r in done]  # type: ignore[arg-type]
    panels = (
        Panel(
            [100.0 * e for e in per_unit],
            "landing error per unit (worse of x, y)",
            f"error (%; {CEILING_PERCENT:g} and more alike)",
            floor=100.0 * FLOOR_PU,
            cmap="viridis",
            ceiling=CEILING_PERCENT,
        ),
        Panel(
            counts,
            f"worse joint's error in A/D counts (tolerance {tolerance:.3g})",
            "error (A/D counts)",
            floor=FLOOR_COUNTS,
            cmap="viridis",
        ),
    )
    return _two_panels(f"{rig.name}: where the {mode} move lands", rig, rows, panels, unit, path)


def robustness_figure(rig: RigConfig, mode: Mode, rows: list[Row], unit: str, path: Path) -> Path:
    samples = next((r["samples"] for r in rows), 0)
    done = [r for r in rows if r["status"] != "unreachable"]
    panels = (
        Panel(
            [float(r["landed_fraction"]) for r in done],  # type: ignore[arg-type]
            "share of the perturbed plants that land",
            "landed (share)",
            floor=None,
            cmap="RdYlGn",
        ),
        Panel(
            [1e6 * float(r["spread_m"]) for r in done],  # type: ignore[arg-type]
            "spread of their landings (largest distance from the mean)",
            "spread (µm)",
            floor=FLOOR_UM,
            cmap="viridis",
        ),
    )
    title = f"{rig.name}: the {mode} move on {samples} perturbed plants"
    return _two_panels(title, rig, rows, panels, unit, path)
