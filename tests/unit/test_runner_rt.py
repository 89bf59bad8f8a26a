"""Real-time settings: applied inside, restored after, refusals recorded with their reason.

prctl runs on Linux (docs/design.md §1): these use its calls directly.
"""

from __future__ import annotations

import errno
import gc
import os
import sys
import threading
from pathlib import Path

import pytest

from prctl.runner import rt
from prctl.runner.rt import check_priority, realtime


def timer_slack() -> int:
    libc = rt._libc()
    assert libc is not None
    return int(libc.prctl(rt.PR_GET_TIMERSLACK, 0, 0, 0, 0))


def test_gc_and_switch_interval_inside_and_after() -> None:
    interval = sys.getswitchinterval()
    assert gc.isenabled()
    with realtime(None) as report:
        assert not gc.isenabled()
        assert sys.getswitchinterval() == pytest.approx(rt.SWITCH_INTERVAL_S)
        assert report.gc_frozen and report.requested_priority is None
        assert report.sched_policy == "SCHED_OTHER" and report.mlockall is False
    assert gc.isenabled() and gc.get_freeze_count() == 0
    assert sys.getswitchinterval() == interval


def test_timer_slack_is_lowered_then_restored() -> None:
    before = timer_slack()
    with realtime(None) as report:
        assert timer_slack() == 1 == report.timer_slack_ns
    assert timer_slack() == before


def test_fifo_obtained_or_refused_is_what_the_report_says() -> None:
    with realtime(5) as report:
        policy = os.sched_getscheduler(0)
        if report.sched_error is None:
            assert policy == os.SCHED_FIFO and report.sched_priority == 5
            assert report.sched_policy == "SCHED_FIFO"
        else:
            assert policy != os.SCHED_FIFO and report.sched_policy == "SCHED_OTHER"
    assert os.sched_getscheduler(0) != os.SCHED_FIFO


def test_refusals_are_recorded_with_their_errno(monkeypatch: pytest.MonkeyPatch) -> None:
    def refuse(*_args: object) -> None:
        raise PermissionError(errno.EPERM, "Operation not permitted")

    monkeypatch.setattr(os, "sched_setscheduler", refuse)
    monkeypatch.setattr(rt, "MCL_CURRENT", 1 << 20)  # an invalid flag: mlockall says EINVAL
    with realtime(10) as report:
        assert os.sched_getscheduler(0) != os.SCHED_FIFO
    assert report.sched_error == "EPERM: Operation not permitted"
    assert report.mlockall is False
    assert report.mlockall_error is not None and report.mlockall_error.startswith("EINVAL")
    assert report.as_dict()["sched_error"] == report.sched_error


def test_priority_range() -> None:
    assert check_priority(10) is None
    assert check_priority(0) == "SCHED_FIFO priorities run from 1 to 99"
    assert check_priority(100) is not None


def test_helper_threads_run_just_below_the_loop_then_go_back() -> None:
    release = threading.Event()
    helper = threading.Thread(target=release.wait)
    helper.start()
    try:
        assert helper.native_id is not None
        tid = helper.native_id
        with realtime(5, [tid]) as report:
            if report.sched_error is None:
                assert report.helper_threads == 1
                assert os.sched_getscheduler(tid) == os.SCHED_FIFO
                assert os.sched_getparam(tid).sched_priority == 4
            else:
                assert report.helper_threads == 0
        assert os.sched_getscheduler(tid) == os.SCHED_OTHER
    finally:
        release.set()
        helper.join()


def test_no_helper_is_raised_without_a_priority() -> None:
    with realtime(None, [threading.get_native_id()]) as report:
        assert report.helper_threads == 0
        assert os.sched_getscheduler(0) == os.SCHED_OTHER


def test_the_shipped_limits_grant_real_time_and_the_lab_setup_installs_them() -> None:
    root = Path(__file__).parents[2]
    limits = (root / "systemd" / "limits.d" / "prctl.conf").read_text()
    granted = {
        item: value
        for domain, _kind, item, value in (
            line.split() for line in limits.splitlines() if line.strip() and line[0] != "#"
        )
        if domain == "@prctl"
    }
    assert int(granted["rtprio"]) >= rt.DEFAULT_PRIORITY
    assert granted["memlock"] == "unlimited"
    for guide in ("systemd/README.md", "hal/README.md"):
        assert (
            "install -m 0644 systemd/limits.d/prctl.conf /etc/security/limits.d/"
            in (root / guide).read_text()
        )


def test_fifo_only_is_the_scheduling_alone_and_is_undone() -> None:
    before = os.sched_getscheduler(0)
    with rt.fifo_only(7):
        inside = os.sched_getscheduler(0)
        assert gc.isenabled()
    assert os.sched_getscheduler(0) == before
    with rt.fifo_only(None):
        assert os.sched_getscheduler(0) == before
    with realtime(7) as report:
        pass
    # obtained exactly when `realtime` obtains it, which records it
    assert (inside == os.SCHED_FIFO) == (report.sched_error is None)


def test_fifo_only_keeps_quiet_about_a_refusal(monkeypatch: pytest.MonkeyPatch) -> None:
    def refuse(*_args: object) -> None:
        raise PermissionError(errno.EPERM, "Operation not permitted")

    monkeypatch.setattr(os, "sched_setscheduler", refuse)
    with rt.fifo_only(7):
        assert os.sched_getscheduler(0) != os.SCHED_FIFO
