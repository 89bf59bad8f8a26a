"""A job's answer settles exactly once, and its waiter sees the value, the error or a timeout."""

from __future__ import annotations

import threading

import pytest

from prctl.service.answer import Answer, SettledTwiceError


def test_a_value_settles_once_and_a_second_settle_raises() -> None:
    answer: Answer[int] = Answer()
    assert not answer.done()
    answer.settle(7)
    assert answer.done()
    with pytest.raises(SettledTwiceError):
        answer.settle(8)
    with pytest.raises(SettledTwiceError):
        answer.fail(ValueError("late"))
    assert answer.result(0) == 7


def test_an_error_is_raised_to_every_waiter_and_cannot_be_replaced() -> None:
    answer: Answer[int] = Answer()
    answer.fail(ValueError("no"))
    with pytest.raises(SettledTwiceError):
        answer.settle(1)
    for _ in range(2):
        with pytest.raises(ValueError, match="no"):
            answer.result(0)


def test_none_is_a_value_like_any_other() -> None:
    answer: Answer[None] = Answer()
    answer.settle(None)
    assert answer.result(0) is None


def test_waiting_times_out_while_unsettled() -> None:
    answer: Answer[int] = Answer()
    with pytest.raises(TimeoutError, match=r"no answer in 0\.01 s"):
        answer.result(0.01)
    assert not answer.done()


def test_a_waiter_wakes_when_another_thread_settles() -> None:
    answer: Answer[str] = Answer()
    settler = threading.Timer(0.05, answer.settle, args=("here",))
    settler.start()
    try:
        assert answer.result(30) == "here"
    finally:
        settler.join()


def test_of_racing_settlers_exactly_one_wins() -> None:
    answer: Answer[int] = Answer()
    losers: list[int] = []
    start = threading.Barrier(4)

    def settle(value: int) -> None:
        start.wait()
        try:
            answer.settle(value)
        except SettledTwiceError:
            losers.append(value)

    threads = [threading.Thread(target=settle, args=(n,)) for n in range(4)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert len(losers) == 3
    assert answer.result(0) not in losers
