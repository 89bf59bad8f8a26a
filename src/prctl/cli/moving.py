"""The shell of the commands that move the rig, `prctl run` and `prctl identify`.

Both open the board, confirm what they are about to play, play it under the live view
with the signals caught and the keys unechoed, close the board and print the summary;
one module does it for both, so that what one checks, asks for (real time included) or
how it ends cannot drift from the other. Each command keeps only what differs: what it
plays and how it describes it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from prctl.cli import options

if TYPE_CHECKING:
    from prctl.boards.base import Board
    from prctl.boards.registry import BoardUrl
    from prctl.clock import Clock
    from prctl.config import RigConfig
    from prctl.records.schema import Mode, Pacing
    from prctl.runner import AbortRequest, MoveOptions, PlannedMove, RunResult
    from prctl.runner.progress import ProgressCallback

    #: what a command plays on the open board, with the options, abort and view it is given
    Play = Callable[[Board, MoveOptions, AbortRequest, ProgressCallback], RunResult]

# The options every command that moves the rig takes, declared once so that their names,
# defaults and help stay the same in each.
BoardOption = Annotated[
    str | None, typer.Option("--board", help="board URL (default: the rig's board)")
]
YesOption = Annotated[bool, typer.Option("--yes", help="start without asking for confirmation")]
VirtualTimeOption = Annotated[
    bool,
    typer.Option("--virtual-time", help="simulated time, as fast as it runs (sim:// only)"),
]
RunsDirOption = Annotated[
    str, typer.Option("--runs-dir", help="where run directories are made", metavar="PATH")
]
RtPriorityOption = Annotated[
    int | None, typer.Option("--rt-priority", help=options.RT_PRIORITY_HELP)
]
NoRtOption = Annotated[bool, typer.Option("--no-rt", help=options.NO_RT_HELP)]
PacingOption = Annotated[
    str,
    typer.Option(
        "--pacing",
        help="who keeps the time: board (the table played on the board's clock), host "
        "(the host's loop) or auto (the board when it can pace; pid: the host)",
    ),
]


@dataclass(frozen=True)
class RunSetup:
    """The options a run that moves the rig shares, checked before the board is opened."""

    config: RigConfig
    url: BoardUrl
    clock: Clock
    runs: Path
    rt_priority: int | None
    yes: bool


def check(
    config: RigConfig,
    what: str,
    board: str | None,
    runs_dir: str,
    yes: bool,
    virtual_time: bool,
    rt_priority: int | None,
    no_rt: bool,
) -> RunSetup:
    """The shared options, in the commands' order, each refused in one line before anything
    is touched; `what` is the run as the refusal of an unconfirmable one names it (the
    move, the experiment)."""
    priority = options.rt_priority(rt_priority, no_rt, virtual_time=virtual_time)
    url = options.board_url(board, config)
    runs = options.runs_dir(runs_dir, config.name)
    clock = options.run_clock(url, virtual_time, yes, what)
    return RunSetup(config, url, clock, runs, priority, yes)


def move_rig(
    setup: RunSetup,
    play: Play,
    *,
    describe: Callable[[PlannedMove], list[str]],
    question: str,
    mode: Mode = "feedforward",
    pacing: Pacing = "auto",
    move_time: float | None = None,
    heading: tuple[str, ...] = (),
) -> RunResult:
    """Open the board, play, close it and print `heading` and the summary.

    `describe` gives the lines shown once the run is planned, before `question` is asked
    (unless `--yes`); a no leaves the board untouched but for its zeroing.
    """
    import sys
    from contextlib import ExitStack

    from prctl.boards.registry import open_board
    from prctl.cli.terminal import no_echo
    from prctl.records.summary import summary_lines
    from prctl.runner import AbortRequest, MoveOptions, abort_on_signals
    from prctl.runner.view import LiveView

    abort = AbortRequest()
    view = LiveView(sys.stdout, interactive=sys.stdout.isatty())
    with ExitStack() as during_run:

        def confirm(planned: PlannedMove) -> bool:
            for line in describe(planned):
                typer.echo(line)
            if not setup.yes and not _ask(question):
                return False
            # From here on SIGINT and SIGTERM stop the loop at a tick boundary, and keys
            # typed meanwhile are not echoed into the view.
            during_run.enter_context(abort_on_signals(abort))
            during_run.enter_context(no_echo(sys.stdin))
            return True

        during_run.enter_context(view)
        device = open_board(setup.url, setup.config, setup.clock)
        # only once the board is open: a board that cannot be opened is refused first
        samples = setup.config.control.start_samples
        typer.echo(f"measuring the start pose ({samples} samples) ...")
        try:
            settings = MoveOptions(
                mode=mode,
                pacing=pacing,
                move_time=move_time,
                rt_priority=setup.rt_priority,
                runs_dir=setup.runs,
                board_url=setup.url.text,
                confirm=confirm,
                helper_threads=(view.native_id,),
            )
            result = play(device, settings, abort, view.update)
        finally:
            closing = _close(device)
    if closing is not None:
        # The run's record already says whether its final 0 V write returned.
        typer.echo(f"warning: closing the board failed: {closing}", err=True)
    for line in (*heading, *summary_lines(result.meta)):
        typer.echo(line)
    return result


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
