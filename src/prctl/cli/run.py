"""`prctl run`: one move with a live view; prints the run directory."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from prctl.cli import moving, options

if TYPE_CHECKING:
    from prctl.boards.base import Board
    from prctl.runner import AbortRequest, MoveOptions, PlannedMove, RunResult
    from prctl.runner.progress import ProgressCallback


def run(
    rig: Annotated[str, typer.Option("--rig", help=options.RIG_HELP)],
    x: Annotated[str | None, typer.Option("--x", help=options.X_HELP)] = None,
    y: Annotated[str | None, typer.Option("--y", help=options.Y_HELP)] = None,
    board: moving.BoardOption = None,
    yes: moving.YesOption = False,
    virtual_time: moving.VirtualTimeOption = False,
    runs_dir: moving.RunsDirOption = "runs",
    mode: Annotated[
        str, typer.Option("--mode", help="feedforward (the thesis's open loop) or pid")
    ] = "feedforward",
    pacing: moving.PacingOption = "auto",
    rt_priority: moving.RtPriorityOption = None,
    no_rt: moving.NoRtOption = False,
    move_time: Annotated[
        str | None,
        typer.Option("--move-time", help="move time (default the rig's); " + options.TIME_HELP),
    ] = None,
    plot: Annotated[
        bool,
        typer.Option("--plot", help="draw the run's figures into RUN_DIR/figures (prctl plot)"),
    ] = False,
) -> None:
    """Run one move as TRQJOHN.C ran it: measure, plan, confirm, play, settle.

    Exit 0 done; 1 aborted or failed (outputs zeroed, record kept); 2 bad input or the
    move declined at the prompt, nothing moved; 130 Ctrl-C during the move.
    """
    from prctl.records.meta import planned_meta
    from prctl.records.summary import board_kind, plan_lines
    from prctl.runner import Target, run_move

    # Everything is checked before the board is opened: a refusal touches nothing.
    config = options.rig(rig)
    point = options.picture_point(x, y, config)
    target = Target(point.x_m, point.y_m, point.x, point.y)
    duration = None if move_time is None else options.move_time(move_time)
    chosen_mode = options.mode(mode)
    chosen_pacing = options.pacing(pacing, chosen_mode)
    setup = moving.check(config, "the move", board, runs_dir, yes, virtual_time, rt_priority, no_rt)
    url = setup.url.text

    def describe(planned: PlannedMove) -> list[str]:
        start, plan = planned.start.as_meta(), planned_meta(planned.table)
        return [
            f"board: {url} ({board_kind(url)})",
            point.describe(),
            *plan_lines(start, plan, planned.mode, point.unit),
        ]

    def play(
        device: Board, settings: MoveOptions, abort: AbortRequest, view: ProgressCallback
    ) -> RunResult:
        return run_move(config, device, setup.clock, target, settings, abort=abort, progress=view)

    result = moving.move_rig(
        setup,
        play,
        describe=describe,
        question=f"start the move on the {_board_named(url)} to {point.typed()}?",
        mode=chosen_mode,
        pacing=chosen_pacing,
        move_time=duration,
        heading=(point.describe(),),
    )
    if plot:
        from prctl.units import typed_length_unit

        _plot(result.run_dir, typed_length_unit(point.x))
    typer.echo(str(result.run_dir))
    raise typer.Exit(result.exit_code)


def _board_named(url: str) -> str:
    """The board as the prompt names it; real hardware stands out in bold red."""
    from prctl.boards.registry import capabilities
    from prctl.records.summary import board_kind

    if capabilities(url).simulated:
        return "simulated board"
    return typer.style(f"{board_kind(url)} ({url})", fg="red", bold=True)


def _plot(run_dir: Path, length_unit: str) -> None:
    """The figures of the run just made, lengths in the unit the target was typed in; a
    failure to draw them leaves its exit code alone."""
    from prctl.cli.plot import draw_figures
    from prctl.errors import PrctlError

    try:
        rendered = draw_figures(run_dir, length_unit=length_unit)
    except (PrctlError, OSError) as exc:
        typer.echo(f"warning: figures not drawn: {exc}", err=True)
        return
    typer.echo(f"figures: {rendered.index}")
