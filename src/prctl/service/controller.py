"""The service's core: the board's owner and its one control thread.

Every board call happens on the control thread: it runs one job at a time (a move,
or zeroing the outputs) and feeds systemd's watchdog while idle and during a move
(`prctl.service.watchdog`). While idle it reads the board's inputs twice a second:
`status` then shows where the rig is, and the D/A loop-back channels prove the
outputs are at 0 V (a board that stops answering shows there too).

Its caller, the loop process's channel thread (`prctl.service.loop_end`), never touches
the board nor waits on the control thread while it runs a tick: it sets the move's abort
flag or hands over a job and is told its answer (`prctl.service.jobs`). At
each change of state and with each progress snapshot of a move the controller hands its
`Status` to `on_status`, which the service publishes for the API process
(`prctl.service.snapshot`).

A move is the runner's `run_move`, unchanged: it measures the start pose on the
board the service keeps open (the rig may have been moved by hand since the last
move), plans and checks the table, and plays it with the runner's real-time settings.
The request itself is the operator's confirmation, so there is no question; the
request is answered once the move's first tick has run (its run directory exists), or
with the refusal when it cannot start (nothing moved).
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from prctl.boards.base import Board, Inputs
from prctl.clock import Clock
from prctl.config import RigConfig
from prctl.errors import (
    ApiErrorCode,
    BoardError,
    ConfigError,
    MoveCancelledError,
    RecordError,
    UnreachableError,
)
from prctl.records.listing import outcome, read_meta
from prctl.records.schema import Mode, Pacing
from prctl.runner import MoveOptions, Progress, RunResult, Target, run_move
from prctl.runner.progress import progress_fields
from prctl.runner.sensors import THETA_POT, XOA_POT, pose_from_volts
from prctl.service.jobs import Job, MoveJob, ZeroJob
from prctl.service.messages import busy_refusal
from prctl.service.protocol import RequestError
from prctl.service.replies import (
    Aborting,
    IdleInputs,
    MoveStatus,
    State,
    Status,
    Zeroed,
)
from prctl.service.systemd import Notifier
from prctl.service.watchdog import Pinger, WatchedBoard

log = logging.getLogger("prctl.service")

#: how often the idle control thread reads the board's inputs
IDLE_READ_S = 0.5


@dataclass(frozen=True)
class MoveSettings:
    """What every move of this service shares (the `prctl serve` options)."""

    runs_dir: Path
    board_url: str
    rt_priority: int | None = None


class Controller:
    def __init__(
        self,
        rig: RigConfig,
        board: Board,
        clock: Clock,
        notifier: Notifier,
        settings: MoveSettings,
        on_status: Callable[[Status], None] | None = None,
    ) -> None:
        self.rig = rig
        self.settings = settings
        self._on_status = on_status
        self._clock = clock
        self._notifier = notifier
        self._ping = Pinger(notifier, notifier.watchdog_interval)
        self._board = WatchedBoard(board, self._ping)
        self._wake = threading.Condition()
        self._job: Job | None = None
        self._last: dict[str, Any] | None = None
        #: the latest idle read: (time.monotonic(), volts), or the board's error
        self._idle: tuple[float, Inputs] | None = None
        self._board_error: str | None = None
        self._stopping = False
        self._helpers: tuple[int, ...] = ()
        self._thread = threading.Thread(target=self._run, name="prctl-control", daemon=True)

    # -- the channel thread's side: quick, never blocks the control thread -------------

    def start(self, helpers: tuple[int, ...] = ()) -> None:
        """Start the control thread. `helpers`: native ids of the other threads of the
        process, raised to SCHED_FIFO just below the loop during each move with
        `rt_priority`: one that holds the interpreter's lock when a busier process
        preempts it would otherwise keep the loop waiting for the lock."""
        self._helpers = helpers
        self._thread.start()

    @property
    def alive(self) -> bool:
        return self._thread.is_alive()

    def begin_move(
        self,
        target: Target,
        mode: Mode,
        move_time: float | None,
        label: str,
        pacing: Pacing = "auto",
    ) -> MoveJob:
        """Hand over a move without waiting: its `answer` settles once its first tick ran."""
        job = MoveJob(target, mode, move_time, label, pacing)
        self._submit(job)
        return job

    def begin_zero(self) -> ZeroJob:
        job = ZeroJob()
        self._submit(job)
        return job

    def abort(self, reason: str) -> Aborting:
        with self._wake:
            job = self._job
        if not isinstance(job, MoveJob):
            raise RequestError(ApiErrorCode.IDLE, "no move is running; nothing to abort")
        job.abort.request(reason)
        self._publish()
        return Aborting(job.run_dir)

    def status(self) -> Status:
        with self._wake:
            job, last, stopping = self._job, self._last, self._stopping
        move = None
        if isinstance(job, MoveJob):
            progress = job.progress
            move = MoveStatus(
                run_dir=job.run_dir,
                label=job.label,
                target=job.target,
                mode=job.mode,
                aborting=job.abort.is_set(),
                progress=None if progress is None else progress_fields(progress),
            )
        return Status(
            state=_state(job),
            stopping=stopping,
            rig=self.rig.name,
            rig_source=self.rig.source,
            board=self.settings.board_url,
            board_error=self._board_error,
            inputs=self._idle_inputs() if job is None else None,
            last=last,
            move=move,
        )

    def stop(self, reason: str, timeout: float | None = None) -> None:
        """Refuse new work, abort the move (its record is kept), end the control thread
        (waiting at most `timeout`: see `alive`)."""
        with self._wake:
            self._stopping = True
            job = self._job
            self._wake.notify_all()
        if isinstance(job, MoveJob):
            job.abort.request(reason)
        self._publish()
        if self._thread.is_alive():
            self._thread.join(timeout)

    def _idle_inputs(self) -> IdleInputs | None:
        idle = self._idle
        if idle is None:
            return None
        read_at, volts = idle
        pose = pose_from_volts(self.rig, volts[THETA_POT], volts[XOA_POT])
        return IdleInputs(
            age_s=time.monotonic() - read_at,
            ai_v=list(volts),
            theta_rad=pose.theta,
            xoa_m=pose.xoa,
        )

    def _submit(self, job: Job) -> None:
        with self._wake:
            current = self._job
            run_dir = current.run_dir if isinstance(current, MoveJob) else None
            refusal = busy_refusal(self._stopping, _state(current), run_dir)
            if refusal is not None:
                raise refusal
            self._job = job
            self._wake.notify_all()
        self._publish()

    def _publish(self) -> None:
        if self._on_status is not None:
            self._on_status(self.status())

    # -- the control thread -----------------------------------------------------------

    def _run(self) -> None:
        self._publish()
        while True:
            with self._wake:
                if self._job is None and not self._stopping:
                    due = self._ping.until_due()
                    self._wake.wait(IDLE_READ_S if due is None else min(due, IDLE_READ_S))
                job, stopping = self._job, self._stopping
            self._ping()
            if job is not None:
                try:
                    self._do(job)
                finally:
                    with self._wake:
                        self._job = None
                    self._publish()
                    job.close()
            elif stopping:
                return
            else:
                self._read_idle()

    def _read_idle(self) -> None:
        try:
            volts = self._board.read_inputs()
        except BoardError as exc:
            if self._board_error != str(exc):
                log.error("the board failed while idle: %s", exc)
            self._board_error = str(exc)
            self._publish()
            return
        self._board_error = None
        self._idle = (time.monotonic(), volts)
        self._publish()

    def _do(self, job: Job) -> None:
        if isinstance(job, MoveJob):
            self._move(job)
            return
        try:
            self._board.zero()
        except BoardError as exc:
            job.refuse(ApiErrorCode.FAILED, f"board error: {exc}")
            return
        log.info("outputs zeroed on request")
        job.hold(Zeroed())

    def _move(self, job: MoveJob) -> None:
        self._notifier.status(f"moving to {job.label}: measuring the start pose")
        log.info("move to %s (%s): measuring the start pose", job.label, job.mode)
        options = MoveOptions(
            mode=job.mode,
            move_time=job.move_time,
            pacing=job.pacing,
            rt_priority=self.settings.rt_priority,
            runs_dir=self.settings.runs_dir,
            board_url=self.settings.board_url,
            helper_threads=self._helpers,
        )
        try:
            result = run_move(
                self.rig,
                self._board,
                self._clock,
                job.target,
                options,
                abort=job.abort,
                progress=lambda p: self._on_progress(job, p),
            )
        except (ConfigError, UnreachableError) as exc:
            self._refused(job, ApiErrorCode.BAD_REQUEST, str(exc))
        except MoveCancelledError as exc:
            self._refused(job, ApiErrorCode.CANCELLED, str(exc))
        except RecordError as exc:
            # the runs dir's disk is full or gone: tried, failed, nothing moved
            self._refused(job, ApiErrorCode.FAILED, str(exc))
        except BoardError as exc:
            self._refused(job, ApiErrorCode.FAILED, f"board error: {exc}")
            self._zero_quietly()
        except Exception as exc:
            # run_move re-raises an unexpected error once the record is saved
            log.exception("move to %s failed", job.label)
            self._zero_quietly()
            self._refused(job, ApiErrorCode.FAILED, f"{type(exc).__name__}: {exc}")
            if job.run_dir is not None:
                self._finished(job, Path(job.run_dir), None)
        else:
            self._finished(job, result.run_dir, result)

    def _on_progress(self, job: MoveJob, progress: Progress) -> None:
        """Runs on the loop's thread: store, and at a stage change tell systemd."""
        previous = job.progress
        job.progress = progress
        if progress.run_dir is not None and job.run_dir is None:
            job.run_dir = progress.run_dir
            # published before the answer, so that a client told "started" sees the move
            self._publish()
            job.started(progress.run_dir)
        else:
            self._publish()
        changed = previous is None or previous.stage != progress.stage
        if changed and progress.stage in ("move", "settle"):
            verb = "moving to" if progress.stage == "move" else "settling at"
            self._notifier.status(f"{verb} {job.label}: {progress.run_dir}")

    def _refused(self, job: MoveJob, code: ApiErrorCode, message: str) -> None:
        log.info("move to %s refused (%s): %s", job.label, code, message)
        job.refuse(code, message)
        self._notifier.status(self._idle_status())

    def _finished(self, job: MoveJob, run_dir: Path, result: RunResult | None) -> None:
        meta = result.meta if result is not None else read_meta(run_dir)
        if meta is not None:
            exit_code = result.exit_code if result is not None else meta["status"].exit_code
            done = outcome(run_dir, meta, exit_code)
            with self._wake:
                self._last = done
            log.info("move to %s %s", job.label, " | ".join(done["summary"]))
        self._notifier.status(self._idle_status())

    def _idle_status(self) -> str:
        last = self._last
        if last is None:
            return "idle: board open, outputs zeroed"
        error = last.get("error_pu") or {}
        figures = ""
        if error.get("x") is not None and error.get("y") is not None:
            figures = f", error x {error['x'] * 100:+.2f} %, y {error['y'] * 100:+.2f} %"
        return f"idle; last move {last['status']}{figures} ({last['dir']})"

    def _zero_quietly(self) -> None:
        try:
            self._board.zero()
        except BoardError as exc:
            log.error("zeroing the outputs failed: %s", exc)


def _state(job: Job | None) -> State:
    if job is None:
        return "idle"
    return "moving" if isinstance(job, MoveJob) else "zeroing"
