"""A job's outcome is held until the controller lets go of it; a started move answers at once."""

from __future__ import annotations

import pytest

from prctl.errors import ApiErrorCode
from prctl.runner import Target
from prctl.service.jobs import MoveJob, ZeroJob
from prctl.service.protocol import RequestError
from prctl.service.replies import Started, Zeroed


def move_job() -> MoveJob:
    return MoveJob(Target(0.0, 0.0), "feedforward", None, "home")


def test_a_zero_jobs_result_is_delivered_only_at_close() -> None:
    job = ZeroJob()
    job.hold(Zeroed())
    assert not job.answer.done()
    job.close()
    assert job.answer.result(0) == Zeroed()


def test_the_first_refusal_held_wins() -> None:
    job = move_job()
    job.refuse(ApiErrorCode.BAD_REQUEST, "out of reach")
    job.refuse(ApiErrorCode.FAILED, "and then the board")
    job.close()
    with pytest.raises(RequestError) as info:
        job.answer.result(0)
    assert (info.value.code, info.value.message) == ("bad-request", "out of reach")


def test_a_started_move_is_answered_at_once_and_a_later_refusal_is_dropped() -> None:
    job = move_job()
    job.started("runs/r1")
    assert (job.run_dir, job.answer.result(0)) == ("runs/r1", Started("runs/r1"))
    job.refuse(ApiErrorCode.FAILED, "the move failed after its first tick")
    job.close()  # the answer stands: the failure shows in the run record
    assert job.answer.result(0) == Started("runs/r1")


def test_a_job_closed_without_an_outcome_fails() -> None:
    job = ZeroJob()
    job.close()
    with pytest.raises(RequestError) as info:
        job.answer.result(0)
    assert info.value.code == ApiErrorCode.FAILED
    assert info.value.message == "the job ended without an answer"
