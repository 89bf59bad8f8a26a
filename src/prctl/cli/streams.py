"""Standard streams that can die without changing a move's outcome.

An operator pipes `prctl run ... | head -1`, closes the terminal or starts it with stderr
closed; none of that may turn a completed move into an exit 1 with a traceback, nor
abort it. So, before any command runs:

- a closed fd 0, 1 or 2 is opened on /dev/null, so that no file the run opens (a
  samples.csv) takes the number and receives what was meant for the terminal;
- `sys.stdout` and `sys.stderr` write through `_Droppable`: once a write fails because
  the reader went away (EPIPE, or EIO from a hung-up terminal), the fd is pointed at
  /dev/null and the rest of the output is dropped, silently;
- each write runs with SIGPIPE blocked in the writing thread, and the SIGPIPE a failed
  write raised is taken back: only a SIGPIPE someone sent (`kill -PIPE`) reaches the
  move's signal handler and ends the move (`runner.abort`).
"""

from __future__ import annotations

import errno
import io
import os
import signal
import sys
from typing import Any

#: what a write to a reader that went away fails with
GONE = frozenset({errno.EPIPE, errno.EIO, errno.EBADF, errno.ECONNRESET})


def _to_devnull(fd: int) -> None:
    null = os.open(os.devnull, os.O_WRONLY if fd else os.O_RDONLY)
    if null != fd:
        os.dup2(null, fd)
        os.close(null)


class _Droppable(io.FileIO):
    """A raw fd whose writes become no-ops once its reader has gone."""

    def write(self, b: Any) -> int:
        size = memoryview(b).nbytes
        before = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGPIPE})
        try:
            written = super().write(b)
        except OSError as exc:
            if exc.errno not in GONE:
                raise
            _to_devnull(self.fileno())
            if exc.errno == errno.EPIPE and signal.SIGPIPE not in before:
                # The failed write's own SIGPIPE, pending on this thread only.
                signal.sigtimedwait({signal.SIGPIPE}, 0)
            return size
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, before)
        return size if written is None else written


def _text(fd: int, errors: str) -> io.TextIOWrapper:
    raw = _Droppable(fd, "w", closefd=False)
    interactive = raw.isatty()
    return io.TextIOWrapper(
        io.BufferedWriter(raw),
        encoding="utf-8",
        errors=errors,
        line_buffering=interactive,
        write_through=fd == 2,
    )


def guard_standard_streams() -> None:
    """Make fds 0–2 exist and `sys.stdout`/`sys.stderr` survive their reader (main only)."""
    for fd in (0, 1, 2):
        try:
            os.fstat(fd)
        except OSError:
            _to_devnull(fd)
    if sys.stdin is None:
        sys.stdin = io.TextIOWrapper(io.FileIO(0, "r", closefd=False))
    # Streams someone else has replaced (a test's capture) are theirs to keep.
    if sys.stdout is None or sys.stdout is sys.__stdout__:
        sys.stdout = _text(1, "surrogateescape")
    if sys.stderr is None or sys.stderr is sys.__stderr__:
        sys.stderr = _text(2, "backslashreplace")
