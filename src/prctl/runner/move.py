"""One move (docs/design.md §7), usable without the command line.

`run_move` measures the start pose, plans and checks the table before anything moves,
asks for confirmation, then plays the table and the settle on the fixed-rate loop while
the record is written. Every way out of the loop (done, abort request, safety trip,
board fault, exception) goes through the same exit: zero the outputs, close the samples,
write the final `meta.json` (into space reserved before tick 0: a disk that fills during
the move stops the recording, not the move, which then ends `failed`). The service runs
it in a thread with an `AbortRequest` it sets from elsewhere and a progress callback
that stores the latest snapshot.
"""

from __future__ import annotations

import shutil
from collections.abc import Callable
from contextlib import ExitStack
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from prctl.boards.base import Board, zero_with_retries
from prctl.clock import Clock
from prctl.config import RigConfig
from prctl.errors import (
    EXIT_INTERRUPTED,
    BoardError,
    MoveCancelledError,
    MoveDeclinedError,
    RecordError,
    SafetyError,
)
from prctl.plan.moveplan import plan_table
from prctl.plan.planner import Pose
from prctl.records import buffer as col
from prctl.records.buffer import SampleBuffer
from prctl.records.legacy import write_legacy_inputs
from prctl.records.liveness import RunDirLock
from prctl.records.meta import final_meta, initial_meta
from prctl.records.schema import (
    MOVE,
    ErrorMeta,
    FinalMeta,
    Kind,
    Meta,
    ReachedMeta,
    RunStatus,
    SettleMeta,
    meta_to_json,
)
from prctl.records.tablefile import save_table
from prctl.records.writer import (
    FINAL_HEADROOM,
    ReservedJson,
    SampleWriter,
    create_run_dir,
    json_ready,
    write_json_atomic,
)
from prctl.runner.abort import AbortRequest
from prctl.runner.control import ControlLaw, control_law
from prctl.runner.loop import FixedRateLoop
from prctl.runner.move_types import (
    MoveOptions,
    PlannedMove,
    Prepared,
    RecordKind,
    RunResult,
    Target,
)
from prctl.runner.outcome import error_counts, final_pose, picture_error, picture_point, reached
from prctl.runner.progress import Progress, ProgressCallback
from prctl.runner.rt import RtReport, fifo_only, realtime
from prctl.runner.safety import SafetyMonitor
from prctl.runner.sensors import ai_lsb
from prctl.runner.start import StartPose, measure_start
from prctl.runner.stats import timing_figures
from prctl.runner.tick import MoveTick

#: attempts at the final 0 V write before the record says the outputs may be live
ZERO_ATTEMPTS = 3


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
    record = RecordKind(kind, prepared.identify)
    return _play(rig, board, clock, planned, options, abort, notify, record, prepared)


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
    kind: RecordKind,
    prepared: Prepared,
) -> RunResult:
    table = planned.table
    settle_ticks = round(rig.control.settle_time / rig.control.period)
    law = prepared.law or control_law(rig, table, settle_ticks, options.mode)
    samples = SampleBuffer(law.schedule.ticks)
    record = _open_record(rig, board, clock, planned, options, samples, settle_ticks, kind)
    run_dir, meta, writer = record.run_dir, record.meta, record.writer
    try:
        loop = FixedRateLoop(
            clock, rig.control.period, rig.control.max_overruns_in_row, rig.control.max_gap
        )
        tick = MoveTick(
            rig,
            board,
            clock,
            law,
            samples,
            SafetyMonitor(rig, law.schedule, prepared.must_move),
            loop,
            notify,
            str(run_dir),
        )
        outcome = _Outcome()
        try:
            with realtime(options.rt_priority, [writer.native_id, *options.helper_threads]) as rt:
                _run_loop(loop, law, tick, abort, outcome)
                zero_error = _zero(board)
        finally:
            writer.close()
        if zero_error is not None:
            outcome.problems.append(f"the outputs could not be zeroed: {zero_error}")
            if outcome.status is RunStatus.COMPLETED:
                outcome.stop(RunStatus.FAILED, f"the outputs could not be zeroed: {zero_error}")
        _recording_failed(outcome, writer.error)
        try:
            write_legacy_inputs(run_dir / "legacy", _played_inputs(samples))
        except OSError as exc:
            _recording_failed(outcome, f"writing legacy/ failed ({exc.strerror})")
        done: Meta = json_ready(
            _finish(rig, planned, meta, samples, loop, tick, rt, outcome, zero_error is None)
        )
        if kind.identify is not None:
            # as it stands at the end: an adaptive experiment's law fills it in as it plays
            done["identify"] = json_ready(kind.identify)
        # Into the space reserved at the start: a full disk cannot cost the record its end.
        record.final.replace(meta_to_json(done))
    finally:
        # Until here a reader shows the record `running`; from here on it is final.
        record.lock.release()
    notify(Progress("done", run_dir=str(run_dir), status=outcome.status))
    if outcome.pending is not None:
        raise outcome.pending
    return RunResult(outcome.status, outcome.reason, outcome.exit_code, run_dir, done)


@dataclass(frozen=True)
class _Record:
    run_dir: Path
    meta: Meta
    writer: SampleWriter
    #: meta.json's final version, its space reserved
    final: ReservedJson
    #: held until the final meta.json is in place: a reader tells a live move by it
    lock: RunDirLock


def _open_record(
    rig: RigConfig,
    board: Board,
    clock: Clock,
    planned: PlannedMove,
    options: MoveOptions,
    samples: SampleBuffer,
    settle_ticks: int,
    kind: RecordKind,
) -> _Record:
    """The run directory, the running meta.json and the samples' writer, before tick 0.

    A disk that cannot take them is `RecordError` (nothing has moved yet), and the partial
    run directory is removed: a record that never started would read as `running`.
    """
    table = planned.table
    target = planned.target
    try:
        with ExitStack() as opened:
            run_dir = create_run_dir(options.runs_dir, rig.name, datetime.now())
            opened.callback(shutil.rmtree, run_dir, ignore_errors=True)
            lock = RunDirLock(run_dir)
            opened.callback(lock.release)
            save_table(run_dir, table)
            meta = initial_meta(
                rig=rig,
                board=board,
                board_url=options.board_url,
                clock=clock,
                target=target.as_meta(),
                start=planned.start.as_meta(),
                table=table,
                mode=options.mode,
                settle_ticks=settle_ticks,
            )
            meta["kind"] = kind.kind
            if kind.identify is not None:
                meta["identify"] = kind.identify
            running = meta_to_json(meta)
            size = write_json_atomic(run_dir / "meta.json", running)
            final = ReservedJson(run_dir / "meta.json", size + FINAL_HEADROOM)
            writer = SampleWriter(run_dir / "samples.csv", samples).start()
            opened.pop_all()
    except OSError as exc:
        raise RecordError(
            f"cannot start the run record under {options.runs_dir} "
            f"({exc.strerror or exc}); nothing moved"
        ) from None
    return _Record(run_dir, meta, writer, final, lock)


def _recording_failed(outcome: _Outcome, error: str | None) -> None:
    """A move whose record lost data ends `failed`, unless it already ended worse."""
    if error is None:
        return
    outcome.problems.append(error)
    if outcome.status is RunStatus.COMPLETED:
        outcome.stop(RunStatus.FAILED, f"{error}; the move ran to its end")


def _run_loop(
    loop: FixedRateLoop, law: ControlLaw, tick: MoveTick, abort: AbortRequest, outcome: _Outcome
) -> None:
    """Run the loop and turn every way it can end into the outcome (never raises); a
    settle whose joints have landed ends the loop early, as a completed move."""

    def stop() -> bool:
        return abort.is_set() or law.settled

    try:
        if not loop.run(law.schedule.ticks, tick, stop) and abort.is_set():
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
    counts = None
    progress: ReachedMeta = {"theta": None, "xoa": None}
    planned_end = Pose(float(tr.theta[-1]), float(tr.xoa[-1]))
    if measured is not None:
        pose, used = measured
        x_reached, y_reached = picture_point(rig, pose)
        final = {
            "theta_rad": pose.theta,
            "xoa_m": pose.xoa,
            "samples": used,
            "picture_x_m": x_reached,
            "picture_y_m": y_reached,
        }
        error = picture_error(rig, target.x_m, target.y_m, pose).as_meta()
        counts = error_counts(rig, planned_end, pose)
        progress = _reached(rig, start, planned_end, pose)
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
        counts=counts,
        settle=_settle(rig, tick.law, outcome.status),
        timing=timing,
        clipped=(tick.clipped[0], tick.clipped[1]),
        rt=rt.as_dict(),
        board_counts=tick.board.link_counts(),
        outputs_zeroed=zeroed,
        problems=outcome.problems,
    )


def _settle(rig: RigConfig, law: ControlLaw, status: RunStatus) -> SettleMeta | None:
    """How the pid mode's settle ended (None in feedforward mode: it always runs out)."""
    if law.pids is None:
        return None
    tolerance = {"theta_rad": law.landing[0].tolerance, "xoa_m": law.landing[1].tolerance}
    period = rig.control.period
    if law.landed_at is not None:
        time_s = (law.landed_at - law.schedule.move_ticks + 1) * period
        return {"ended": "landed", "time_s": time_s, "tolerance": tolerance}
    if status is RunStatus.COMPLETED:
        time_s = (law.schedule.ticks - law.schedule.move_ticks) * period
        return {"ended": "time_limit", "time_s": time_s, "tolerance": tolerance}
    return {"ended": None, "time_s": None, "tolerance": tolerance}


def _reached(rig: RigConfig, start: Pose, planned: Pose, final: Pose) -> ReachedMeta:
    """Per axis, the fraction of the planned travel covered (a stuck axis shows here)."""
    lsb = ai_lsb(rig)
    return {
        "theta": reached(start.theta, planned.theta, final.theta, 4 * lsb * rig.theta.sensor_gain),
        "xoa": reached(start.xoa, planned.xoa, final.xoa, 4 * lsb * rig.xoa.sensor_gain),
    }
