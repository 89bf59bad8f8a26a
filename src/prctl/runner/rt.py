"""Real-time settings for the loop's thread, each recorded as obtained or refused.

Always: the garbage collector collected, frozen and disabled (a collection is a
multi-millisecond pause), the timer slack at 1 ns (Linux rounds sleeps up by 50 µs
otherwise) and a short GIL switch interval (a helper thread holding the GIL delays the
loop's wake-up by up to that long). With a priority: SCHED_FIFO for the calling thread
(threads started earlier keep their own policy) and mlockall (no page faults mid-move),
and SCHED_FIFO one step lower for the helper threads named (the sample writer, the
view): a helper holding the GIL must not be starved by other work while the loop waits
for the GIL (priority inversion). Everything is restored on exit.
"""

from __future__ import annotations

import ctypes
import errno
import gc
import os
import sys
from collections.abc import Iterable, Iterator
from contextlib import ExitStack, contextmanager, suppress
from dataclasses import asdict, dataclass
from typing import Any

PR_SET_TIMERSLACK = 29
PR_GET_TIMERSLACK = 30
MCL_CURRENT = 1
MCL_FUTURE = 2
#: the SCHED_FIFO priority `prctl run` and `prctl serve` ask for unless told otherwise:
#: below the kernel's threaded interrupt handlers (50), so that a USB board's handler
#: still preempts the loop that waits for its reply
DEFAULT_PRIORITY = 40
#: the GIL hand-over interval during the loop (Python's default is 5 ms)
SWITCH_INTERVAL_S = 0.0002


@dataclass
class RtReport:
    """What the loop got; each `*_error` says why a setting was refused (None: obtained)."""

    requested_priority: int | None = None
    sched_policy: str = "SCHED_OTHER"
    sched_priority: int = 0
    sched_error: str | None = None
    mlockall: bool = False
    mlockall_error: str | None = None
    helper_threads: int = 0
    helper_error: str | None = None
    timer_slack_ns: int | None = None
    timer_slack_error: str | None = None
    gc_frozen: bool = False
    switch_interval_s: float = 0.0

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


def _why(exc: OSError) -> str:
    code = errno.errorcode.get(exc.errno or 0, str(exc.errno))
    return f"{code}: {exc.strerror}"


def _libc() -> ctypes.CDLL | None:
    if not sys.platform.startswith("linux"):
        return None
    return ctypes.CDLL(None, use_errno=True)


def _call(libc: ctypes.CDLL, name: str, *args: int) -> int:
    result = int(getattr(libc, name)(*args))
    if result == -1:
        code = ctypes.get_errno()
        raise OSError(code, os.strerror(code))
    return result


def check_priority(priority: int) -> str | None:
    """None when `priority` is a valid SCHED_FIFO priority, else what the valid range is."""
    if not hasattr(os, "SCHED_FIFO"):
        return None
    low = os.sched_get_priority_min(os.SCHED_FIFO)
    high = os.sched_get_priority_max(os.SCHED_FIFO)
    if low <= priority <= high:
        return None
    return f"SCHED_FIFO priorities run from {low} to {high}"


@contextmanager
def realtime(priority: int | None, helpers: Iterable[int] = ()) -> Iterator[RtReport]:
    """Apply the settings for the duration of the loop; yields what was obtained.

    `helpers`: native thread ids of the threads that serve the loop.
    """
    report = RtReport(requested_priority=priority)
    libc = _libc()
    with ExitStack() as undo:
        _timer_slack(libc, report, undo)
        if priority is not None:
            _fifo(priority, report, undo)
            if report.sched_error is None:
                _fifo_helpers(max(1, priority - 1), helpers, report, undo)
            _mlock(libc, report, undo)
        undo.callback(sys.setswitchinterval, sys.getswitchinterval())
        sys.setswitchinterval(SWITCH_INTERVAL_S)
        report.switch_interval_s = sys.getswitchinterval()
        gc.collect()
        gc.freeze()
        gc.disable()
        undo.callback(gc.unfreeze)
        undo.callback(gc.enable)
        report.gc_frozen = True
        yield report


@contextmanager
def fifo_only(priority: int | None) -> Iterator[None]:
    """SCHED_FIFO alone for the calling thread, for the board traffic before the loop
    (the start pose's reads: over a serial link on a busy machine, each reply must be
    read in time too). A refusal is left to `realtime`, which records it."""
    with ExitStack() as undo:
        if priority is not None:
            _fifo(priority, RtReport(), undo)
        yield


def _timer_slack(libc: ctypes.CDLL | None, report: RtReport, undo: ExitStack) -> None:
    if libc is None:
        report.timer_slack_error = "not Linux"
        return
    try:
        previous = _call(libc, "prctl", PR_GET_TIMERSLACK, 0, 0, 0, 0)
        _call(libc, "prctl", PR_SET_TIMERSLACK, 1, 0, 0, 0)
        undo.callback(libc.prctl, PR_SET_TIMERSLACK, previous, 0, 0, 0)
        report.timer_slack_ns = _call(libc, "prctl", PR_GET_TIMERSLACK, 0, 0, 0, 0)
    except OSError as exc:
        report.timer_slack_error = _why(exc)


def _fifo(priority: int, report: RtReport, undo: ExitStack) -> None:
    if not hasattr(os, "sched_setscheduler"):
        report.sched_error = "no sched_setscheduler on this system"
        return
    policy, param = os.sched_getscheduler(0), os.sched_getparam(0)
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
    except OSError as exc:
        report.sched_error = _why(exc)
        return
    undo.callback(os.sched_setscheduler, 0, policy, param)
    report.sched_policy = "SCHED_FIFO"
    report.sched_priority = os.sched_getparam(0).sched_priority


def _fifo_helpers(priority: int, helpers: Iterable[int], report: RtReport, undo: ExitStack) -> None:
    for tid in helpers:
        policy, param = os.sched_getscheduler(tid), os.sched_getparam(tid)
        try:
            os.sched_setscheduler(tid, os.SCHED_FIFO, os.sched_param(priority))
        except OSError as exc:
            report.helper_error = _why(exc)
            continue
        undo.callback(_restore_thread, tid, policy, param)
        report.helper_threads += 1


def _restore_thread(tid: int, policy: int, param: os.sched_param) -> None:
    with suppress(ProcessLookupError):  # a thread that has ended has nothing to restore
        os.sched_setscheduler(tid, policy, param)


def _mlock(libc: ctypes.CDLL | None, report: RtReport, undo: ExitStack) -> None:
    if libc is None:
        report.mlockall_error = "not Linux"
        return
    try:
        _call(libc, "mlockall", MCL_CURRENT | MCL_FUTURE)
    except OSError as exc:
        report.mlockall_error = _why(exc)
        return
    undo.callback(libc.munlockall)
    report.mlockall = True
