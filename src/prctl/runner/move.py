"""One move (SPEC.md §7), usable without the command line.

`run_move` measures the start pose, plans and checks the table before anything moves,
asks for confirmation, then plays the table and the settle on the fixed-rate loop while
the record is written. Every way out of the loop (done, abort request, safety trip,
board fault, exception) goes through the same exit: zero the outputs, close the samples,
write the final `meta.json`. The service runs it in a thread with an `AbortRequest` it
sets from elsewhere and a progress callback that stores the latest snapshot.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from prctl.boards.base import Board, zero_with_retries
from prctl.clock import Clock
from prctl.config import RigConfig
from prctl.errors import EXIT_INTERRUPTED, BoardError, MoveCancelledError, SafetyError
from prctl.plan.inverse_model import CommandTable
from prctl.plan.moveplan import plan_table
from prctl.plan.planner import Pose
from prctl.records import buffer as col
from prctl.records.buffer import SampleBuffer
from prctl.records.legacy import write_legacy_inputs
from prctl.records.meta import final_meta, initial_meta
from prctl.records.schema import (
    MOVE,
    ErrorMeta,
    FinalMeta,
    Meta,
    Mode,
    ReachedMeta,
    RunStatus,
    meta_to_json,
)
from prctl.records.tablefile import save_table
from prctl.records.writer import SampleWriter, create_run_dir, json_ready, write_json_atomic
from prctl.runner.abort import AbortRequest
from prctl.runner.control import control_law
from prctl.runner.loop import FixedRateLoop
from prctl.runner.outcome import final_pose, picture_error, reached
from prctl.runner.progress import Progress, ProgressCallback
from prctl.runner.rt import RtReport, fifo_only, realtime
from prctl.runner.safety import SafetyMonitor
from prctl.runner.sensors import ai_lsb
from prctl.runner.start import StartPose, measure_start
from prctl.runner.stats import timing_figures
from prctl.runner.tick import MoveTick

#: attempts at the final 0 V write before the record says the outputs may be live
ZERO_ATTEMPTS = 3


@dataclass(frozen=True)
class Target:
    """The picture point to bring under the camera, in the picture's frame (m)."""

    x_m: float
    y_m: float


@dataclass(frozen=True)
class PlannedMove:
    """What the operator confirms: where the rig is, and the table it will play."""

    start: StartPose
    table: CommandTable
    target: Target
    mode: Mode


@dataclass(frozen=True)
class MoveOptions:
    mode: Mode = "feedforward"
    move_time: float | None = None
    rt_priority: int | None = None
    runs_dir: Path = Path("runs")
    board_url: str = ""
    #: asked after planning; False cancels (nothing moved). None: no question.
    confirm: Callable[[PlannedMove], bool] | None = None
    #: native ids of the caller's threads that serve the move (e.g. its view): with
    #: `rt_priority` they run at SCHED_FIFO just below the loop for the move's duration
    helper_threads: tuple[int, ...] = ()


@dataclass(frozen=True)
class RunResult:
    status: RunStatus
    reason: str
    exit_code: int
    run_dir: Path
    meta: Meta = field(repr=False)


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
    abort = abort or AbortRequest()
    notify = progress or _ignore
    notify(Progress("start"))
    with fifo_only(options.rt_priority):
        start = measure_start(rig, board, abort)
    table = plan_table(rig, start.pose, target.x_m, target.y_m, move_time=options.move_time)
    planned = PlannedMove(start=start, table=table, target=target, mode=options.mode)
    notify(Progress("planned", ticks=table.trajectory.ticks))
    if options.confirm is not None and not options.confirm(planned):
        raise MoveCancelledError("move declined; nothing moved")
    if abort.is_set():
        raise MoveCancelledError(f"{abort.reason}; nothing moved")
    return _play(rig, board, clock, planned, options, abort, notify)


def _ignore(_progress: Progress) -> None:
    pass


@dataclass
class _Outcome:
    status: RunStatus = RunStatus.COMPLETED
    reason: str = ""
    #: an abort request's or an interrupt's own code, which outranks the status's
    override: int | None = None
    pending: BaseException | None = None
    problems: list[str] = field(default_factory=list)

    def stop(self, status: RunStatus, reason: str, exit_code: int | None = None) -> None:
        self.status, self.reason, self.override = status, reason, exit_code

    @property
    def exit_code(self) -> int:
        return self.status.exit_code if self.override is None else self.override


def _play(
    rig: RigConfig,
    board: Board,
    clock: Clock,
    planned: PlannedMove,
    options: MoveOptions,
    abort: AbortRequest,
    notify: ProgressCallback,
) -> RunResult:
    table = planned.table
    settle_ticks = round(rig.control.settle_time / rig.control.period)
    law = control_law(rig, table, settle_ticks, options.mode)
    samples = SampleBuffer(law.schedule.ticks)
    run_dir = create_run_dir(options.runs_dir, rig.name, datetime.now())
    save_table(run_dir, table)
    target = planned.target
    meta = initial_meta(
        rig=rig,
        board=board,
        board_url=options.board_url,
        clock=clock,
        target=(target.x_m, target.y_m),
        start=planned.start.as_meta(),
        table=table,
        mode=options.mode,
        settle_ticks=settle_ticks,
    )
    write_json_atomic(run_dir / "meta.json", meta_to_json(meta))
    writer = SampleWriter(run_dir / "samples.csv", samples).start()
    loop = FixedRateLoop(
        clock, rig.control.period, rig.control.max_overruns_in_row, rig.control.max_gap
    )
    tick = MoveTick(
        rig,
        board,
        clock,
        law,
        samples,
        SafetyMonitor(rig, law.schedule),
        loop,
        notify,
        str(run_dir),
    )
    outcome = _Outcome()
    try:
        with realtime(options.rt_priority, [writer.native_id, *options.helper_threads]) as rt:
            _run_loop(loop, law.schedule.ticks, tick, abort, outcome)
            zero_error = _zero(board)
    finally:
        writer.close()
    if zero_error is not None:
        outcome.problems.append(f"the outputs could not be zeroed: {zero_error}")
        if outcome.status is RunStatus.COMPLETED:
            outcome.stop(RunStatus.FAILED, f"the outputs could not be zeroed: {zero_error}")
    if writer.error is not None:
        outcome.problems.append(writer.error)
    done: Meta = json_ready(
        _finish(rig, planned, meta, samples, loop, tick, rt, outcome, zero_error is None)
    )
    write_legacy_inputs(run_dir / "legacy", _played_inputs(samples))
    write_json_atomic(run_dir / "meta.json", meta_to_json(done))
    notify(Progress("done", run_dir=str(run_dir), status=outcome.status))
    if outcome.pending is not None:
        raise outcome.pending
    return RunResult(outcome.status, outcome.reason, outcome.exit_code, run_dir, done)


def _run_loop(
    loop: FixedRateLoop, ticks: int, tick: MoveTick, abort: AbortRequest, outcome: _Outcome
) -> None:
    """Run the loop and turn every way it can end into the outcome (never raises)."""
    try:
        if not loop.run(ticks, tick, abort.is_set):
            outcome.stop(RunStatus.ABORTED, abort.reason or "abort requested", abort.exit_code)
    except SafetyError as exc:
        outcome.stop(RunStatus.ABORTED, str(exc))
    except BoardError as exc:
        outcome.stop(RunStatus.FAILED, f"board error: {exc}")
    except Exception as exc:
        outcome.stop(RunStatus.FAILED, f"{type(exc).__name__}: {exc}")
        outcome.pending = exc
    except BaseException as exc:
        # KeyboardInterrupt when no signal handler turned SIGINT into an abort request.
        outcome.stop(RunStatus.ABORTED, f"interrupted ({type(exc).__name__})", EXIT_INTERRUPTED)
        outcome.pending = exc


def _zero(board: Board) -> str | None:
    """Drive both outputs to 0 V; None once a zero write returned, else the last error."""
    error = zero_with_retries(board.zero, ZERO_ATTEMPTS, Exception)
    return None if error is None else str(error) or type(error).__name__


def _played_inputs(samples: SampleBuffer) -> NDArray[np.float64]:
    """A/D volts of the table's ticks whose outputs were written (the legacy ch0..ch3)."""
    rows = samples.rows()
    played = (rows[:, col.PHASE] == MOVE) & np.isfinite(rows[:, col.AO0])
    ai: NDArray[np.float64] = rows[played][:, col.AI0 : col.AI3 + 1]
    return ai


def _finish(
    rig: RigConfig,
    planned: PlannedMove,
    meta: Meta,
    samples: SampleBuffer,
    loop: FixedRateLoop,
    tick: MoveTick,
    rt: RtReport,
    outcome: _Outcome,
    zeroed: bool,
) -> Meta:
    rows = samples.rows()
    measured = final_pose(rows)
    target = planned.target
    tr = planned.table.trajectory
    start = planned.start.pose
    final: FinalMeta | None = None
    error: ErrorMeta | None = None
    progress: ReachedMeta = {"theta": None, "xoa": None}
    if measured is not None:
        pose, used = measured
        final = {"theta_rad": pose.theta, "xoa_m": pose.xoa, "samples": used}
        error = picture_error(rig, target.x_m, target.y_m, pose).as_meta()
        progress = _reached(rig, start, Pose(float(tr.theta[-1]), float(tr.xoa[-1])), pose)
    figures = timing_figures(rows)
    # The wake-up that ended a move (or a skipped one) has no sample row, yet it is the
    # lateness the reason names.
    if loop.lateness_max is not None:
        figures["lateness_max_s"] = max(loop.lateness_max, figures["lateness_max_s"] or 0.0)
    timing = {
        "ticks": samples.count,
        "overruns": loop.overruns,
        "skipped_periods": loop.skipped,
        **figures,
    }
    return final_meta(
        meta,
        status=outcome.status,
        reason=outcome.reason,
        final=final,
        reached=progress,
        error=error,
        timing=timing,
        clipped=(tick.clipped[0], tick.clipped[1]),
        rt=rt.as_dict(),
        outputs_zeroed=zeroed,
        problems=outcome.problems,
    )


def _reached(rig: RigConfig, start: Pose, planned: Pose, final: Pose) -> ReachedMeta:
    """Per axis, the fraction of the planned travel covered (a stuck axis shows here)."""
    lsb = ai_lsb(rig)
    return {
        "theta": reached(start.theta, planned.theta, final.theta, 4 * lsb * rig.theta.sensor_gain),
        "xoa": reached(start.xoa, planned.xoa, final.xoa, 4 * lsb * rig.xoa.sensor_gain),
    }
