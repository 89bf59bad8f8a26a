"""A blank Agg figure with a grid of axes, and saving it as PNG."""

from __future__ import annotations

from pathlib import Path

from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from prctl.atomic import write_atomic

#: figure size in inches and resolution of the PNGs
SIZE = (9.0, 6.0)
DPI = 100


def new_figure(title: str, rows: int = 1, cols: int = 1) -> tuple[Figure, list[Axes]]:
    """A titled figure on an Agg canvas and its axes, row by row."""
    fig = Figure(figsize=SIZE, dpi=DPI, layout="constrained")
    FigureCanvasAgg(fig)
    fig.suptitle(title)
    grid = fig.subplots(rows, cols, squeeze=False)
    return fig, [ax for row in grid for ax in row]


def save_png(fig: Figure, path: Path) -> Path:
    return write_atomic(path, lambda partial: fig.savefig(partial, format="png"))
