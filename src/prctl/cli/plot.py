"""`prctl plot`: the figures of a recorded run, and an index page to read them from."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

if TYPE_CHECKING:
    from prctl.figures.render import Rendered

RUN_DIR_HELP = "a run directory (holding meta.json, samples.csv and table.csv)"
OUT_HELP = "directory for the PNGs and index.html (default RUN_DIR/figures)"


def plot(
    run_dir: Annotated[Path, typer.Argument(help=RUN_DIR_HELP)],
    out: Annotated[
        Path | None,
        typer.Option("--out", help=OUT_HELP),
    ] = None,
) -> None:
    """Draw a run's figures (joints, D/A loop-back, XY paths, timing) and an index.html."""
    rendered = draw_figures(run_dir, out)
    typer.echo(f"{len(rendered.pngs)} figures in {rendered.index.parent}")
    typer.echo(str(rendered.index))


def draw_figures(run_dir: Path, out: Path | None = None) -> Rendered:
    """Read the run directory and write its figures and index (default RUN_DIR/figures)."""
    from prctl.figures.render import render_run
    from prctl.records.reader import load_run

    return render_run(load_run(run_dir), out)
