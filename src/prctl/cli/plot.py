"""`prctl plot`: the figures of a recorded run, and an index page to read them from."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

if TYPE_CHECKING:
    from prctl.figures.render import Rendered

RUN_DIR_HELP = "a run directory (holding meta.json, samples.csv and table.csv)"
OUT_HELP = "directory for the PNGs and index.html (default RUN_DIR/figures)"
LENGTH_UNIT_HELP = "length unit of index.html's summary, beside mm (in, mm, cm, m)"


def plot(
    run_dir: Annotated[Path, typer.Argument(help=RUN_DIR_HELP)],
    out: Annotated[str | None, typer.Option("--out", help=OUT_HELP, metavar="PATH")] = None,
    length_unit: Annotated[str, typer.Option("--length-unit", help=LENGTH_UNIT_HELP)] = "in",
) -> None:
    """Draw a run's figures (joints, D/A loop-back, XY paths, timing) and an index.html."""
    from prctl.cli import options

    check_length_unit(length_unit)
    directory = None if out is None else options.output_dir(out, "--out")
    rendered = draw_figures(run_dir, directory, length_unit)
    typer.echo(f"{len(rendered.pngs)} figures in {rendered.index.parent}")
    typer.echo(str(rendered.index))


def check_length_unit(unit: str) -> None:
    """Refuse a unit that is not a length, before the record is read or anything drawn."""
    from prctl.errors import ConfigError
    from prctl.text import shown
    from prctl.units import to_si

    try:
        to_si(f"1 {unit}", "m")
    except ConfigError:
        raise ConfigError(
            f"{shown(unit)} is not a length unit; give one such as in, mm, cm or m",
            key="--length-unit",
        ) from None


def draw_figures(run_dir: Path, out: Path | None = None, length_unit: str = "in") -> Rendered:
    """Read the run directory and write its figures and index (default RUN_DIR/figures)."""
    import numpy as np

    from prctl.cli import options
    from prctl.figures.render import DEFAULT_DIR, render_run
    from prctl.records.reader import load_run

    record = load_run(run_dir)
    try:
        # A damaged record's huge values (1e308) are drawn as off-scale, not warned about
        with np.errstate(over="ignore", invalid="ignore"):
            return render_run(record, out, length_unit)
    except OSError as exc:
        raise options.write_error(exc, out or run_dir / DEFAULT_DIR, "--out") from None
