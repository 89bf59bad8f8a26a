"""`prctl run`: one move with a live view; prints the run directory."""

from __future__ import annotations

import sys
from contextlib import ExitStack
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from prctl.cli import options
from prctl.records.schema import MODES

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
        Path, typer.Option("--runs-dir", help="where run directories are made")
    ] = Path("runs"),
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
    """Run one move (SPEC.md §7): exit 0 done, 1 aborted or failed, 2 bad input, 130 SIGINT."""
    from prctl.boards.registry import open_board, parse_board_url
    from prctl.clock import MonotonicClock, VirtualClock
    from prctl.errors import ConfigError
    from prctl.records.summary import summary_lines
    from prctl.runner import AbortRequest, MoveOptions, Target, abort_on_signals, run_move
    from prctl.runner.view import LiveView

    config = options.rig(rig)
    point = options.picture_point(x, y, config)
    target = Target(point.x_m, point.y_m)
    duration = None if move_time is None else options.duration(move_time, "--move-time")
    if mode not in MODES:
        raise ConfigError(f"unknown mode {mode!r}; choose {' or '.join(MODES)}", key="--mode")
    priority = options.rt_priority(rt_priority, no_rt, virtual_time=virtual_time)
    url = parse_board_url(board or config.board)
    if virtual_time and url.scheme != "sim":
        raise ConfigError(
            f"simulated time drives only the simulator, not {url.scheme}://; drop "
            "--virtual-time or use --board sim://",
            key="--virtual-time",
        )
    if not yes and not sys.stdin.isatty():
        raise ConfigError(
            "stdin is not a terminal, so the move cannot be confirmed; pass --yes to start "
            "it without asking",
            key="--yes",
        )
    clock = VirtualClock() if virtual_time else MonotonicClock()
    abort = AbortRequest()
    view = LiveView(sys.stdout, interactive=sys.stdout.isatty())

    with ExitStack() as during_move:

        def confirm(planned: PlannedMove) -> bool:
            typer.echo(point.describe())
            typer.echo(_plan_text(planned))
            if not yes and not _ask("start the move?"):
                return False
            # From here on SIGINT and SIGTERM stop the loop at a tick boundary.
            during_move.enter_context(abort_on_signals(abort))
            return True

        typer.echo(f"measuring the start pose ({config.control.start_samples} samples) ...")
        during_move.enter_context(view)
        device = open_board(url, config, clock)
        try:
            move_options = MoveOptions(
                mode="pid" if mode == "pid" else "feedforward",
                move_time=duration,
                rt_priority=priority,
                runs_dir=runs_dir,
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
        _plot(result.run_dir)
    typer.echo(str(result.run_dir))
    raise typer.Exit(result.exit_code)


def _ask(question: str) -> bool:
    """A yes/no prompt; Ctrl-C or end of input is a no (the move is cancelled, exit 130)."""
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


def _plot(run_dir: Path) -> None:
    """The figures of the run just made; a failure to draw them leaves its exit code alone."""
    from prctl.cli.plot import draw_figures
    from prctl.errors import PrctlError

    try:
        rendered = draw_figures(run_dir)
    except (PrctlError, OSError) as exc:
        typer.echo(f"warning: figures not drawn: {exc}", err=True)
        return
    typer.echo(f"figures: {rendered.index}")


def _plan_text(planned: PlannedMove) -> str:
    tr = planned.table.trajectory
    start = planned.start.pose
    return (
        f"start: theta {start.theta:+.5f} rad, xoa {start.xoa:.5f} m; planned: theta "
        f"{tr.theta[-1]:+.5f} rad, xoa {tr.xoa[-1]:.5f} m in {tr.t[-1]:.2f} s "
        f"({tr.ticks} ticks, {planned.table.clipped} D/A samples clipped), mode {planned.mode}"
    )
