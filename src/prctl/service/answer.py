"""A job's answer: a value or an error, settled exactly once, awaited by its requester.

The API's thread that hands a job to the control thread waits on this, as on a
`concurrent.futures.Future` or one of ophyd's status objects. Settling twice is a bug
in the controller (two answers for one request, one of them lost), so it raises
instead of being ignored; whoever may settle late asks `done` first. A requester that
cannot wait (the loop process's channel thread, which must stay free for aborts) asks
to be called back instead (`when_done`).
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import Generic, TypeVar, cast

T = TypeVar("T")


class SettledTwiceError(RuntimeError):
    """An answer was settled a second time."""


class Answer(Generic[T]):
    """The one answer to one request; thread-safe."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._done = threading.Event()
        self._value: T | None = None
        self._error: BaseException | None = None
        self._callbacks: list[Callable[[Answer[T]], None]] = []

    def settle(self, value: T) -> None:
        """Answer with `value`; raises `SettledTwiceError` if already answered."""
        self._set(value, None)

    def fail(self, error: BaseException) -> None:
        """Answer with `error`, raised to the waiter; `SettledTwiceError` if answered."""
        self._set(None, error)

    def done(self) -> bool:
        return self._done.is_set()

    def when_done(self, callback: Callable[[Answer[T]], None]) -> None:
        """Call `callback(self)` once settled: at once if it is, else on the settling
        thread (which must therefore be quick)."""
        with self._lock:
            if not self._done.is_set():
                self._callbacks.append(callback)
                return
        callback(self)

    def result(self, timeout: float | None = None) -> T:
        """The value, or raise the error; `TimeoutError` if unsettled after `timeout` s."""
        if not self._done.wait(timeout):
            raise TimeoutError(f"no answer in {timeout:g} s")
        if self._error is not None:
            raise self._error
        # settled with a value, which may itself be None
        return cast(T, self._value)

    def _set(self, value: T | None, error: BaseException | None) -> None:
        with self._lock:
            if self._done.is_set():
                raise SettledTwiceError("this answer was settled already")
            self._value, self._error = value, error
            self._done.set()
            callbacks, self._callbacks = self._callbacks, []
        for callback in callbacks:
            callback(self)
