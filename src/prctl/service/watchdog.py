"""Keeping systemd's watchdog fed from the control thread, and only from there.

The pings prove that the thread which drives the board is alive: it pings while idle
(between waits for work) and during a move through `WatchedBoard`, whose every
`read_inputs` (each start-pose sample, each tick) and every paced poll pings when one
is due. A move stuck
in a board call therefore stops the pings and systemd restarts the service (whose
`ExecStopPost` zeroes the outputs), while a healthy move costs one clock read a tick.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from prctl.boards.base import Board, BoardBase, BoardInfo, Inputs
from prctl.boards.paced import PacedPlayback, PacedRows
from prctl.service.systemd import Notifier


class Pinger:
    """Sends `WATCHDOG=1` when `interval` (s) has passed since the last one; None: never."""

    def __init__(
        self,
        notifier: Notifier,
        interval: float | None,
        now: Callable[[], float] = time.monotonic,
    ) -> None:
        self._notifier = notifier
        self._interval = interval
        self._now = now
        self._due = now()

    def until_due(self) -> float | None:
        """Seconds until the next ping is due (None without a watchdog)."""
        if self._interval is None:
            return None
        return max(0.0, self._due - self._now())

    def __call__(self) -> None:
        if self._interval is None:
            return
        now = self._now()
        if now >= self._due:
            self._notifier.watchdog()
            self._due = now + self._interval


class WatchedBoard(BoardBase):
    """A board whose `read_inputs` also feeds the watchdog; all else is the board's."""

    def __init__(self, board: Board, ping: Callable[[], None]) -> None:
        self._board = board
        self._ping = ping

    @property
    def info(self) -> BoardInfo:
        return self._board.info

    def read_inputs(self) -> Inputs:
        self._ping()
        return self._board.read_inputs()

    def write_outputs(self, ao0_v: float, ao1_v: float) -> None:
        self._board.write_outputs(ao0_v, ao1_v)

    def zero(self) -> None:
        self._board.zero()

    def link_counts(self) -> dict[str, int]:
        return self._board.link_counts()

    def pacing_refusal(self, period_s: float, samples: int) -> str | None:
        return self._board.pacing_refusal(period_s, samples)

    def start_paced(self, table_v: NDArray[np.float64], period_s: float) -> PacedPlayback:
        return _WatchedPlayback(self._board.start_paced(table_v, period_s), self._ping)

    def _release(self) -> None:
        self._board.close()


class _WatchedPlayback:
    """A paced playback whose every `poll` (the board-paced player's heartbeat) pings."""

    def __init__(self, playback: PacedPlayback, ping: Callable[[], None]) -> None:
        self._playback = playback
        self._ping = ping
        self.rate_hz = playback.rate_hz

    def poll(self) -> PacedRows:
        self._ping()
        return self._playback.poll()

    @property
    def finished(self) -> bool:
        return self._playback.finished

    def stop(self) -> None:
        self._playback.stop()
