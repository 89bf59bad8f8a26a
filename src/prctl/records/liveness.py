"""Whether the process writing a `running` record is still alive.

A killed process cannot rewrite its `meta.json`, so `running` on disk alone does not
say a move runs. The runner holds an exclusive `flock` on the run directory from its
creation until the final `meta.json` is in place; the kernel drops it when the
process dies however it dies (SIGKILL, a power cut ends everything anyway). A reader
that can take the lock knows nobody holds it: the record is `interrupted`. flock
locks belong to an open file description, so a service listing its own running
move's directory sees it held too.
"""

from __future__ import annotations

import fcntl
import os
from pathlib import Path

from prctl.records.schema import Meta, RunStatus


class RunDirLock:
    """The exclusive lock a move holds on its run directory while it writes it."""

    def __init__(self, run_dir: Path) -> None:
        self._fd = os.open(run_dir, os.O_RDONLY | os.O_DIRECTORY)
        try:
            fcntl.flock(self._fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            os.close(self._fd)
            raise

    def release(self) -> None:
        """Let go of the lock (again: nothing)."""
        if self._fd >= 0:
            os.close(self._fd)
            self._fd = -1


def is_held(run_dir: Path) -> bool:
    """True while a live process holds `run_dir`'s lock."""
    try:
        fd = os.open(run_dir, os.O_RDONLY | os.O_DIRECTORY)
    except OSError:
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
    except BlockingIOError:
        return True
    finally:
        os.close(fd)
    return False


def as_read(run_dir: Path, meta: Meta) -> Meta:
    """`meta` as a reader shows it: `running` whose process died is `interrupted`."""
    if meta["status"] is not RunStatus.RUNNING or is_held(run_dir):
        return meta
    shown = meta.copy()
    shown["status"] = RunStatus.INTERRUPTED
    shown["reason"] = "the process recording the move ended before the move did"
    return shown
