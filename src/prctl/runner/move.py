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

from prctl.boards.base import Board
from prctl.clock import Clock
from prctl.config import RigConfig
from prctl.errors import MoveCancelledError, MoveDeclinedError
from prctl.plan.moveplan import plan_table
from prctl.records.schema import Kind
from prctl.runner.abort import AbortRequest
from prctl.runner.context import RunContext
from prctl.runner.control import ControlLaw, control_law
from prctl.runner.ending import Ending, Played, final_meta_of
from prctl.runner.loop import FixedRateLoop
from prctl.runner.move_types import MoveOptions, PlannedMove, Prepared, RunResult, Target
from prctl.runner.progress import Progress, ProgressCallback
from prctl.runner.rt import fifo_only, realtime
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
    )
    return _play(ctx)


def _ignore(_progress: Progress) -> None:
    pass


def _play(ctx: RunContext) -> RunResult:
    """The table on the fixed-rate loop, one `MoveTick` a period, into the run's record."""
    control = ctx.rig.control
    law = control_law(ctx.rig, ctx.planned.table, ctx.settle_ticks, ctx.options.mode)
    with ctx.open_record() as record:
        loop = FixedRateLoop(
            ctx.clock, control.period, control.max_overruns_in_row, control.max_gap
        )
        tick = MoveTick(ctx, law, loop, record)
        ending = Ending()
        helpers = [record.writer_thread_id, *ctx.options.helper_threads]
        with realtime(ctx.options.rt_priority, helpers) as rt:
            with ending.playing():
                _run_loop(loop, law, tick, ctx.abort, ending)
            ending.zero_outputs(ctx.board)
        for lost in record.end_rows():
            ending.recording_failed(lost)
        clipped = (tick.clipped[0], tick.clipped[1])
        played = Played(loop.overruns, loop.skipped, loop.lateness_max, clipped, rt)
        done = record.finish(final_meta_of(ctx, record, law, played, ending))
    ctx.notify(Progress("done", run_dir=str(record.run_dir), status=ending.status))
    if ending.pending is not None:
        raise ending.pending
    return RunResult(ending.status, ending.reason, ending.exit_code, record.run_dir, done)


def _run_loop(
    loop: FixedRateLoop, law: ControlLaw, tick: MoveTick, abort: AbortRequest, ending: Ending
) -> None:
    """Run the loop to its end, or to an abort request; a settle whose joints have
    landed ends the loop early, as a completed move."""

    def stop() -> bool:
        return abort.is_set() or law.settled

    if not loop.run(law.schedule.ticks, tick, stop) and abort.is_set():
        ending.abort_requested(abort)
