"""What every backend inherits from prctl.boards.base: the clamp, close-once, the zeroing
retries and the sentence an error gets once the outputs were zeroed (or not)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.typing import NDArray

from prctl.boards.base import BoardBase, after_zeroing, clamp_outputs, zero_with_retries
from prctl.boards.paced import check_table
from prctl.errors import BoardError, BoardTimeoutError


@pytest.mark.parametrize(
    ("command", "clamped"),
    [
        ((1.25, -0.5), (1.25, -0.5)),
        ((5.0, -5.0), (5.0, -5.0)),
        ((5.001, -7.0), (5.0, -5.0)),
        ((-1e9, 1e9), (-5.0, 5.0)),
    ],
)
def test_clamp_limits_each_output_to_the_range(
    command: tuple[float, float], clamped: tuple[float, float]
) -> None:
    assert clamp_outputs(*command, (-5.0, 5.0)) == clamped


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_a_non_finite_command_is_a_fault(bad: float) -> None:
    with pytest.raises(BoardError, match=r"D/A command ao1 = .* V is not a finite voltage"):
        clamp_outputs(0.0, bad, (-5.0, 5.0))


class Recording(BoardBase):
    def __init__(self, fail_zero: bool = False) -> None:
        self.calls: list[str] = []
        self.fail_zero = fail_zero

    def zero(self) -> None:
        self._ensure_open()
        self.calls.append("zero")
        if self.fail_zero:
            raise BoardError("zero failed")

    def _release(self) -> None:
        self.calls.append("release")


def test_close_zeroes_then_releases_once() -> None:
    board = Recording()
    board.close()
    board.close()
    assert board.calls == ["zero", "release"]
    with pytest.raises(BoardError, match="the board is closed"):
        board.zero()


def test_a_failing_zero_still_releases_and_marks_the_board_closed() -> None:
    board = Recording(fail_zero=True)
    with pytest.raises(BoardError, match="zero failed"):
        board.close()
    assert board.calls == ["zero", "release"]
    board.close()
    assert board.calls == ["zero", "release"]


def test_the_context_manager_closes_on_an_exception() -> None:
    board = Recording()
    with pytest.raises(KeyError), board:
        raise KeyError("mid-move")
    assert board.calls == ["zero", "release"]


class _Flaky:
    """A zero that fails its first `failures` calls."""

    def __init__(self, failures: int) -> None:
        self.failures = failures
        self.calls = 0

    def __call__(self) -> None:
        self.calls += 1
        if self.calls <= self.failures:
            raise BoardError(f"attempt {self.calls} failed")


def test_zero_is_retried_until_it_returns() -> None:
    zero = _Flaky(failures=2)
    assert zero_with_retries(zero, 3, BoardError) is None
    assert zero.calls == 3


def test_zero_gives_up_with_the_last_error() -> None:
    zero = _Flaky(failures=5)
    error = zero_with_retries(zero, 2, BoardError)
    assert str(error) == "attempt 2 failed"
    assert zero.calls == 2


def test_zero_is_tried_once_even_with_no_attempts_to_spare() -> None:
    zero = _Flaky(failures=0)
    assert zero_with_retries(zero, 0, BoardError) is None
    assert zero.calls == 1


def test_an_error_zero_does_not_expect_propagates_at_once() -> None:
    def zero() -> None:
        raise KeyError("bug")

    with pytest.raises(KeyError):
        zero_with_retries(zero, 3, BoardError)


def test_an_error_says_the_outputs_were_zeroed_keeping_its_type_and_code() -> None:
    zeroed = after_zeroing(BoardTimeoutError("no reply to EXCHANGE", code=7), None)
    assert type(zeroed) is BoardTimeoutError and zeroed.code == 7
    assert str(zeroed) == "no reply to EXCHANGE; outputs zeroed"


def test_an_error_says_why_zeroing_failed_too() -> None:
    failed = after_zeroing(BoardError("reading A/D channel 1: DEAD_DEV"), "DEAD_DEV")
    assert type(failed) is BoardError and failed.code is None
    assert str(failed) == (
        "reading A/D channel 1: DEAD_DEV; zeroing the outputs failed too (DEAD_DEV)"
    )


def test_a_board_that_says_nothing_cannot_pace_and_says_why() -> None:
    board = Recording()
    refusal = board.pacing_refusal(0.01, 300)
    assert refusal is not None and "cannot pace this board" in refusal
    with pytest.raises(BoardError, match="cannot pace this board"):
        board.start_paced(np.zeros((3, 2)), 0.01)


@pytest.mark.parametrize(
    ("table", "why"),
    [
        (np.zeros((3, 3)), r"\(n, 2\)"),
        (np.zeros((0, 2)), r"\(n, 2\)"),
        (np.array([[0.0, math.nan], [0.0, 0.0]]), "finite"),
        (np.array([[0.0, 0.0], [1.0, 0.0]]), "end with at least one 0 V"),
    ],
)
def test_a_paced_table_is_checked_before_a_board_plays_it(
    table: NDArray[np.float64], why: str
) -> None:
    with pytest.raises(BoardError, match=why):
        check_table(table)
    check_table(np.array([[1.0, -1.0], [0.0, 0.0]]))
