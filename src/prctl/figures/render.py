"""Every figure of a run written as PNG, and the index page that shows them."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from matplotlib.figure import Figure

from prctl.figures.canvas import save_png
from prctl.figures.index import write_index
from prctl.figures.joints import joints_figure
from prctl.figures.loopback import loopback_figure
from prctl.figures.path import path_figure
from prctl.figures.timing import timing_figure
from prctl.records.reader import RunRecord, record_rig
from prctl.units import DEFAULT_LENGTH_UNIT

#: where `prctl plot` puts the figures inside the run directory by default
DEFAULT_DIR = "figures"


@dataclass(frozen=True)
class Rendered:
    index: Path
    pngs: list[Path]


def run_figures(record: RunRecord) -> list[tuple[str, str, Figure]]:
    """(file name, caption, figure) for each figure of the run."""
    geometry = record_rig(record).geometry
    return [
        ("joints.png", "Joints: planned (table) vs measured (samples)", joints_figure(record)),
        ("loopback.png", "D/A commands vs their loop-back A/D channels", loopback_figure(record)),
        ("path.png", "Tip and picture point in the XY plane", path_figure(record, geometry)),
        ("timing.png", "Loop lateness over time and its histogram", timing_figure(record)),
    ]


def render_run(
    record: RunRecord, out_dir: Path | None = None, length_unit: str = DEFAULT_LENGTH_UNIT
) -> Rendered:
    """Write the run's PNGs and index.html (lengths in `length_unit`) to `out_dir`
    (default RUN_DIR/figures)."""
    out = record.path / DEFAULT_DIR if out_dir is None else out_dir
    images = [(save_png(fig, out / name), caption) for name, caption, fig in run_figures(record)]
    index = write_index(out, record, images, length_unit)
    return Rendered(index=index, pngs=[png for png, _ in images])
