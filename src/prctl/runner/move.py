"""One move (docs/design.md §7), usable without the command line.

`run_move` measures the start pose, plans and checks the table before anything moves,
asks for confirmation, then plays the table and the settle on the fixed-rate loop while
the record is written. The confirmed run becomes one `RunContext`; its record
(`records.recording.Recording`) is open from before tick 0 to its final `meta.json`,
and every way out of the loop (done, abort request, safety trip, board fault, exception)
becomes one `Ending` (`ending`) and goes through the same exit: zero the outputs, end
the rows, make the record final (a disk that fills during the move stops the recording,
not the move, which then ends `failed`). The service runs it in a thread with an
`AbortRequest` it sets from elsewhere and a progress callback that stores the latest
snapshot.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

from prctl.boards.base import Board
from prctl.clock import Clock
from prctl.config import RigConfig
from prctl.errors import MoveCancelledError, MoveDeclinedError
from prctl.plan.moveplan import plan_table
from prctl.records.recording import Recording
from prctl.records.schema import Kind
from prctl.runner.abort import AbortRequest
from prctl.runner.context import RunContext, settle_ticks
from prctl.runner.control import ControlLaw, control_law
from prctl.runner.ending import Ending, Played, final_meta_of
from prctl.runner.loop import FixedRateLoop
from prctl.runner.move_types import MoveOptions, PlannedMove, Prepared, RunResult, Target
from prctl.runner.paced import TAIL_SAMPLES, BoardPacedPlayer
from prctl.runner.pacing import REACTIVE_ON_HOST, choose_pacing
from prctl.runner.progress import Progress, ProgressCallback
from prctl.runner.rt import RtReport, fifo_only, realtime
from prctl.runner.start import StartPose, measure_start
from prctl.runner.tick import MoveTick


def run_move(
    rig: RigConfig,
    board: Board,
    clock: Clock,
    target: Target,
    options: MoveOptions | None = None,
    *,
    abort: AbortRequest | None = None,
    progress: ProgressCallback | None = None,
) -> RunResult:
    """Run one move. Bad input raises before anything moves (`ConfigError`,
    `UnreachableError`; `MoveCancelledError` when declined); from the first tick on, the
    outcome is the returned result (an unexpected exception is re-raised after the
    record is saved)."""
    options = options or MoveOptions()
    move_time = options.move_time

    def plan(start: StartPose) -> Prepared:
        table = plan_table(rig, start.pose, target.x_m, target.y_m, move_time=move_time)
        return Prepared(table, target)

    return run_table(rig, board, clock, plan, options, abort=abort, progress=progress)


def run_table(
    rig: RigConfig,
    board: Board,
    clock: Clock,
    plan: Callable[[StartPose], Prepared],
    options: MoveOptions | None = None,
    *,
    kind: Kind = "move",
    abort: AbortRequest | None = None,
    progress: ProgressCallback | None = None,
) -> RunResult:
    """Play the table `plan` makes from the measured start pose, as `run_move` plays a
    move's: the same confirmation, safety, signals, zeroing and record. `kind` and the
    plan's extra keys go into meta.json."""
    options = options or MoveOptions()
    abort = abort or AbortRequest()
    notify = progress or _ignore
    notify(Progress("start"))
    with fifo_only(options.rt_priority):
        start = measure_start(rig, board, abort)
    prepared = plan(start)
    table = prepared.table
    planned = PlannedMove(start=start, table=table, target=prepared.target, mode=options.mode)
    # Decided before the question, so that a refusal (exit 2) leaves nothing to confirm.
    samples = table.trajectory.ticks + settle_ticks(rig) + TAIL_SAMPLES
    reacts = None if prepared.law is None else REACTIVE_ON_HOST
    pacing = choose_pacing(
        options.pacing, options.mode, board, rig.control.period, samples, reacts=reacts
    )
    notify(Progress("planned", ticks=table.trajectory.ticks))
    if options.confirm is not None and not options.confirm(planned):
        raise MoveDeclinedError("move declined; nothing moved")
    if abort.is_set():
        raise MoveCancelledError(f"{abort.reason}; nothing moved")
    ctx = RunContext(
        rig,
        board,
        clock,
        planned,
        options,
        abort,
        notify,
        kind=kind,
        identify=prepared.identify,
        must_move=prepared.must_move,
        law=prepared.law,
        pacing=pacing,
    )
    return _play(ctx)


def _ignore(_progress: Progress) -> None:
    pass


def _play(ctx: RunContext) -> RunResult:
    """The table on its player (the host's fixed-rate loop, or the board's clock) into
    the run's record."""
    law = ctx.law or control_law(ctx.rig, ctx.planned.table, ctx.settle_ticks, ctx.options.mode)
    board_paced = ctx.pacing is not None and ctx.pacing.used == "board"
    with ctx.open_record() as record:
        player: Player = (
            BoardPacedPlayer(ctx, law, record) if board_paced else HostPaced(ctx, law, record)
        )
        ending = Ending()
        helpers = [record.writer_thread_id, *ctx.options.helper_threads]
        with realtime(ctx.options.rt_priority, helpers) as rt:
            with ending.playing():
                player.play(ending)
            ending.zero_outputs(ctx.board)
        for lost in record.end_rows():
            ending.recording_failed(lost)
        played = player.played(rt)
        done = record.finish(final_meta_of(ctx, record, law, played, ending))
    ctx.notify(Progress("done", run_dir=str(record.run_dir), status=ending.status))
    if ending.pending is not None:
        raise ending.pending
    return RunResult(ending.status, ending.reason, ending.exit_code, record.run_dir, done)


class Player(Protocol):
    def play(self, ending: Ending) -> None:
        """Play the table to its end, or to an abort request (`ending` says so); a
        trip or a fault raises."""
        ...

    def played(self, rt: RtReport) -> Played:
        """What it counted, once it has played."""
        ...


class HostPaced:
    """The fixed-rate loop, one `MoveTick` a period."""

    def __init__(self, ctx: RunContext, law: ControlLaw, record: Recording) -> None:
        control = ctx.rig.control
        self.ctx = ctx
        self.law = law
        self.loop = FixedRateLoop(
            ctx.clock, control.period, control.max_overruns_in_row, control.max_gap
        )
        self.tick = MoveTick(ctx, law, self.loop, record)

    def play(self, ending: Ending) -> None:
        """A settle whose joints have landed ends the loop early, as a completed move."""
        abort, law = self.ctx.abort, self.law

        def stop() -> bool:
            return abort.is_set() or law.settled

        if not self.loop.run(law.schedule.ticks, self.tick, stop) and abort.is_set():
            ending.abort_requested(abort)

    def played(self, rt: RtReport) -> Played:
        loop, clipped = self.loop, self.tick.clipped
        pacing = None if self.ctx.pacing is None else self.ctx.pacing.as_meta()
        return Played(
            loop.overruns, loop.skipped, loop.lateness_max, (clipped[0], clipped[1]), rt, pacing
        )
