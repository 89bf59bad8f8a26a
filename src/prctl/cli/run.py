"""`prctl run`: one move with a live view; prints the run directory."""

from __future__ import annotations

import sys
from contextlib import ExitStack
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from prctl.cli import options

if TYPE_CHECKING:
    from prctl.boards.base import Board
    from prctl.runner import PlannedMove


def run(
    rig: Annotated[str, typer.Option("--rig", help=options.RIG_HELP)],
    x: Annotated[str | None, typer.Option("--x", help=options.X_HELP)] = None,
    y: Annotated[str | None, typer.Option("--y", help=options.Y_HELP)] = None,
    board: Annotated[
        str | None, typer.Option("--board", help="board URL (default: the rig's board)")
    ] = None,
    yes: Annotated[
        bool, typer.Option("--yes", help="start without asking for confirmation")
    ] = False,
    virtual_time: Annotated[
        bool,
        typer.Option("--virtual-time", help="simulated time, as fast as it runs (sim:// only)"),
    ] = False,
    runs_dir: Annotated[
        str, typer.Option("--runs-dir", help="where run directories are made", metavar="PATH")
    ] = "runs",
    mode: Annotated[
        str, typer.Option("--mode", help="feedforward (the thesis's open loop) or pid")
    ] = "feedforward",
    rt_priority: Annotated[
        int | None, typer.Option("--rt-priority", help=options.RT_PRIORITY_HELP)
    ] = None,
    no_rt: Annotated[bool, typer.Option("--no-rt", help=options.NO_RT_HELP)] = False,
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
    from prctl.boards.registry import open_board
    from prctl.cli.terminal import no_echo
    from prctl.records.meta import planned_meta
    from prctl.records.summary import board_kind, plan_lines, summary_lines
    from prctl.runner import AbortRequest, MoveOptions, Target, abort_on_signals, run_move
    from prctl.runner.view import LiveView

    # Everything is checked before the board is opened: a refusal touches nothing.
    config = options.rig(rig)
    point = options.picture_point(x, y, config)
    target = Target(point.x_m, point.y_m, point.x, point.y)
    duration = None if move_time is None else options.move_time(move_time)
    chosen_mode = options.mode(mode)
    priority = options.rt_priority(rt_priority, no_rt, virtual_time=virtual_time)
    url = options.board_url(board, config)
    runs = options.runs_dir(runs_dir, config.name)
    clock = options.run_clock(url, virtual_time, yes, "the move")
    abort = AbortRequest()
    view = LiveView(sys.stdout, interactive=sys.stdout.isatty())

    with ExitStack() as during_move:

        def confirm(planned: PlannedMove) -> bool:
            typer.echo(f"board: {url.text} ({board_kind(url.text)})")
            typer.echo(point.describe())
            start, plan = planned.start.as_meta(), planned_meta(planned.table)
            for line in plan_lines(start, plan, planned.mode, point.unit):
                typer.echo(line)
            question = f"start the move on the {_board_named(url.text)} to {point.typed()}?"
            if not yes and not _ask(question):
                return False
            # From here on SIGINT and SIGTERM stop the loop at a tick boundary, and keys
            # typed meanwhile are not echoed into the view.
            during_move.enter_context(abort_on_signals(abort))
            during_move.enter_context(no_echo(sys.stdin))
            return True

        during_move.enter_context(view)
        device = open_board(url, config, clock)
        # only once the board is open: a board that cannot be opened is refused first
        typer.echo(f"measuring the start pose ({config.control.start_samples} samples) ...")
        try:
            move_options = MoveOptions(
                mode=chosen_mode,
                move_time=duration,
                rt_priority=priority,
                runs_dir=runs,
                board_url=url.text,
                confirm=confirm,
                helper_threads=(view.native_id,),
            )
            result = run_move(
                config, device, clock, target, move_options, abort=abort, progress=view.update
            )
        finally:
            closing = _close(device)
    if closing is not None:
        # The move's record already says whether its final 0 V write returned.
        typer.echo(f"warning: closing the board failed: {closing}", err=True)
    typer.echo(point.describe())
    for line in summary_lines(result.meta):
        typer.echo(line)
    if plot:
        from prctl.units import typed_length_unit

        _plot(result.run_dir, typed_length_unit(point.x))
    typer.echo(str(result.run_dir))
    raise typer.Exit(result.exit_code)


def _board_named(url: str) -> str:
    """The board as the prompt names it; real hardware stands out in bold red."""
    from prctl.records.summary import board_kind

    if url.startswith("sim:"):
        return "simulated board"
    return typer.style(f"{board_kind(url)} ({url})", fg="red", bold=True)


def _ask(question: str) -> bool:
    """A yes/no prompt; Ctrl-C or end of input is a no (declined: exit 2, nothing moved)."""
    try:
        return typer.confirm(question, default=False)
    except typer.Abort:
        typer.echo()
        return False


def _close(device: Board) -> str | None:
    """Close the board (which zeroes it again); the error, if it fails, as a line."""
    from prctl.errors import BoardError

    try:
        device.close()
    except BoardError as exc:
        return str(exc)
    return None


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
