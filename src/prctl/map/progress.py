"""Progress of a long sweep on stderr: moves done, their rate, the time left.

On a terminal one line is rewritten in place; otherwise (a log) a line is printed at
most every `LOG_EVERY_S` seconds, so a sweep of hours does not flood it.
"""

from __future__ import annotations

import sys
import time

LOG_EVERY_S = 10.0


class ProgressLine:
    def __init__(self, total: int) -> None:
        self.total = total
        self.started = time.monotonic()
        self.last = self.started
        self.tty = sys.stderr.isatty()
        self.shown = False

    def text(self, done: int, now: float) -> str:
        elapsed = max(now - self.started, 1e-9)
        rate = done / elapsed
        left = (self.total - done) / rate if rate > 0 else float("inf")
        return (
            f"map: {done}/{self.total} moves, {rate:.0f} moves/s, {left:.0f} s left"
            if done < self.total
            else f"map: {done} moves in {elapsed:.1f} s ({rate:.0f} moves/s)"
        )

    def update(self, done: int) -> None:
        now = time.monotonic()
        if self.tty:
            print(f"\r{self.text(done, now)}\033[K", end="", file=sys.stderr, flush=True)
            self.shown = True
        elif now - self.last >= LOG_EVERY_S or done == self.total:
            print(self.text(done, now), file=sys.stderr, flush=True)
            self.last = now

    def close(self) -> None:
        if self.tty and self.shown:
            print(file=sys.stderr, flush=True)
