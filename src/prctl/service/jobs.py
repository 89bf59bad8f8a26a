"""The two kinds of work the control thread does, and how each is answered.

A job is handed over by the loop process's channel thread, which is told its answer,
a `concurrent.futures.Future` settled once (a second settling raises). A move is
answered as soon as its first tick ran (its run directory exists), on the loop's
thread. Any other outcome, a refusal or a zero job's result, is held until the control
thread has let go of the job (`close`), so that a client told of it may send its next
request at once without being refused as busy.
"""

from __future__ import annotations

from concurrent.futures import Future
from dataclasses import dataclass, field
from typing import Generic, TypeVar

from prctl.errors import ApiErrorCode
from prctl.records.schema import Mode, Pacing
from prctl.runner import AbortRequest, Progress, Target
from prctl.service.protocol import RequestError
from prctl.service.replies import Started, Zeroed

R = TypeVar("R")


@dataclass(eq=False, kw_only=True)
class _Job(Generic[R]):
    answer: Future[R] = field(default_factory=Future)
    #: the outcome `close` delivers, unless the job was answered before
    _held: R | RequestError | None = field(default=None, init=False)

    def hold(self, outcome: R | RequestError) -> None:
        """The answer when the job ends: the first one held wins, and none once the
        job was answered."""
        if self._held is None and not self.answer.done():
            self._held = outcome

    def refuse(self, code: ApiErrorCode, message: str) -> None:
        self.hold(RequestError(code, message))

    def close(self) -> None:
        """Deliver the held outcome: called once the controller is free for the next job."""
        if self.answer.done():
            return
        held = self._held
        if held is None:
            held = RequestError(ApiErrorCode.FAILED, "the job ended without an answer")
        if isinstance(held, RequestError):
            self.answer.set_exception(held)
        else:
            self.answer.set_result(held)


@dataclass(eq=False)
class MoveJob(_Job[Started]):
    """A move to `target`; the API thread may abort it and read its progress."""

    target: Target
    mode: Mode
    move_time: float | None
    #: the target as requested, for the status lines
    label: str
    pacing: Pacing = "auto"
    abort: AbortRequest = field(default_factory=AbortRequest)
    #: the latest snapshot, stored by the loop's thread (a reference swap)
    progress: Progress | None = None
    run_dir: str | None = None

    def started(self, run_dir: str) -> None:
        """The first tick ran: answer now, the move goes on."""
        self.run_dir = run_dir
        self.answer.set_result(Started(run_dir))


@dataclass(eq=False)
class ZeroJob(_Job[Zeroed]):
    """Drive the outputs to 0 V."""


Job = MoveJob | ZeroJob
