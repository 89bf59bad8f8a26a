"""How a run ended, and the final meta.json assembled from it and from the rows.

Every way out of playing a table (done, abort request, safety trip, board fault, a bug,
an interrupt) becomes one `Ending`: the status, its reason, the exit code, the problems
met on the way out. `final_meta_of` then makes the record's end from the ending, the
rows and what the player counted (`Played`). Kept apart from `move` so that a second
player of a table ends its runs the same way and writes the same record.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field

from prctl.boards.base import Board, zero_with_retries
from prctl.config import RigConfig
from prctl.errors import EXIT_INTERRUPTED, BoardError, SafetyError
from prctl.plan.planner import Pose
from prctl.records.meta import final_meta
from prctl.records.recording import Recording
from prctl.records.schema import (
    ErrorMeta,
    FinalMeta,
    Meta,
    PacingMeta,
    ReachedMeta,
    RunStatus,
    SettleMeta,
)
from prctl.records.writer import json_ready
from prctl.runner.abort import AbortRequest
from prctl.runner.context import RunContext
from prctl.runner.control import ControlLaw
from prctl.runner.outcome import error_counts, final_pose, picture_error, picture_point, reached
from prctl.runner.rt import RtReport
from prctl.runner.sensors import ai_lsb
from prctl.runner.stats import timing_figures

#: attempts at the final 0 V write before the record says the outputs may be live
ZERO_ATTEMPTS = 3


@dataclass
class Ending:
    """How a run ended: `completed` until something stopped it. The first stop on the
    loop's way out is the status; the zero write and the record's losses may make a
    completed run `failed`, never a worse ending better."""

    status: RunStatus = RunStatus.COMPLETED
    reason: str = ""
    #: the exit code an abort request or an interrupt asked for, which outranks the status's
    requested_exit_code: int | None = None
    #: an unexpected exception, raised again once the record is final
    pending: BaseException | None = None
    problems: list[str] = field(default_factory=list)
    #: true only once a zero write returned
    outputs_zeroed: bool = False

    def stop(self, status: RunStatus, reason: str, exit_code: int | None = None) -> None:
        self.status, self.reason, self.requested_exit_code = status, reason, exit_code

    @property
    def exit_code(self) -> int:
        requested = self.requested_exit_code
        return self.status.exit_code if requested is None else requested

    @contextmanager
    def playing(self) -> Iterator[None]:
        """Whatever the block raises becomes the ending (never raises)."""
        try:
            yield
        except SafetyError as exc:
            self.stop(RunStatus.ABORTED, str(exc))
        except BoardError as exc:
            self.stop(RunStatus.FAILED, f"board error: {exc}")
        except Exception as exc:
            self.stop(RunStatus.FAILED, f"{type(exc).__name__}: {exc}")
            self.pending = exc
        except BaseException as exc:
            # KeyboardInterrupt when no signal handler turned SIGINT into an abort request.
            self.stop(RunStatus.ABORTED, f"interrupted ({type(exc).__name__})", EXIT_INTERRUPTED)
            self.pending = exc

    def abort_requested(self, abort: AbortRequest) -> None:
        """Stopped by `abort` before the table's end: aborted, with its reason and code."""
        self.stop(RunStatus.ABORTED, abort.reason or "abort requested", abort.exit_code)

    def zero_outputs(self, board: Board) -> None:
        """Drive both outputs to 0 V, `ZERO_ATTEMPTS` times at most; zeroed only once a
        zero write returned, else the run fails with the last error."""
        failure = zero_with_retries(board.zero, ZERO_ATTEMPTS, Exception)
        self.outputs_zeroed = failure is None
        if failure is not None:
            error = str(failure) or type(failure).__name__
            self.problems.append(f"the outputs could not be zeroed: {error}")
            if self.status is RunStatus.COMPLETED:
                self.stop(RunStatus.FAILED, f"the outputs could not be zeroed: {error}")

    def recording_failed(self, error: str) -> None:
        """A run whose record lost data ends `failed`, unless it already ended worse."""
        self.problems.append(error)
        if self.status is RunStatus.COMPLETED:
            self.stop(RunStatus.FAILED, f"{error}; the move ran to its end")


@dataclass(frozen=True)
class Played:
    """What a player counted while playing the table, besides the rows it recorded."""

    overruns: int
    skipped_periods: int
    #: the latest any wake-up was, those without a row (skipped, fatal) included
    lateness_max: float | None
    #: D/A samples clipped per axis (theta, xoa)
    clipped: tuple[int, int]
    rt: RtReport
    #: who kept the time and, board-paced, the rate and the polls' lateness
    pacing: PacingMeta | None = None


def final_meta_of(
    ctx: RunContext, record: Recording, law: ControlLaw, played: Played, ending: Ending
) -> Meta:
    """The final meta.json: the record's running meta with what its rows show, ended as
    `ending` says."""
    rig, planned = ctx.rig, ctx.planned
    rows = record.samples.rows()
    measured = final_pose(rows)
    target = planned.target
    tr = planned.table.trajectory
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
        progress = _reached(rig, planned.start.pose, planned_end, pose)
    figures = timing_figures(rows)
    # The wake-up that ended a move (or a skipped one) has no sample row, yet it is the
    # lateness the reason names.
    if played.lateness_max is not None:
        figures["lateness_max_s"] = max(played.lateness_max, figures["lateness_max_s"] or 0.0)
    timing = {
        "ticks": record.samples.count,
        "overruns": played.overruns,
        "skipped_periods": played.skipped_periods,
        **figures,
    }
    meta = final_meta(
        record.meta,
        status=ending.status,
        reason=ending.reason,
        final=final,
        reached=progress,
        error=error,
        counts=counts,
        settle=_settle(rig, law, ending.status),
        timing=timing,
        clipped=played.clipped,
        rt=played.rt.as_dict(),
        board_counts=ctx.board.link_counts(),
        outputs_zeroed=ending.outputs_zeroed,
        problems=ending.problems,
        pacing=played.pacing,
    )
    if ctx.identify is not None:
        # as it stands at the end: an adaptive experiment's law fills it in as it plays
        meta["identify"] = json_ready(ctx.identify)
    return meta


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
