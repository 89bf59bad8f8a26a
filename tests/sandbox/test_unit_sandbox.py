"""The shipped unit's sandbox, rebuilt with seccomp, against the real libusb and the loop.

`systemd-analyze` (tests/service/test_units.py) checks that the unit is well formed and
how tight it is, not that the driver stack still works inside it: libusb_init failed
under `RestrictAddressFamilies=AF_UNIX` while every test passed (issue 18). Here the
unit's RestrictAddressFamilies, SystemCallFilter (with SystemCallErrorNumber and
SystemCallArchitectures), MemoryDenyWriteExecute and PrivateNetwork are applied to a
child as systemd applies them (tests/sandbox/confine.py), and the child runs Debian's
libusb, the uldaq backend on the libuldaq double, and the loop's real-time settings.
"""

from __future__ import annotations

import errno
import json
import os
import signal
import socket
import sys
from pathlib import Path
from typing import Any

import pytest

from prctl.boards.serial.emulator import SerialEmulator
from prctl.clock import MonotonicClock
from prctl.config import load_rig
from tests.doubles.libuldaq import harness
from tests.sandbox.confine import run_confined
from tests.sandbox.policy import UNIT, Listed, Policy, merge_list, read_policy, with_setting

#: the unit's sandbox: seccomp-confined child processes
pytestmark = pytest.mark.slow

LIBUSB_ERROR_OTHER = -99
SERIAL = "01ABCDEF"
NO_SANDBOX = Policy(
    syscalls=None,
    syscall_errno=None,
    families=None,
    deny_write_execute=False,
    private_network=False,
)


def probe(policy: Policy) -> dict[str, Any]:
    """What tests/sandbox/probe.py reports from inside `policy`."""
    proc = run_confined(policy, [sys.executable, "-m", "tests.sandbox.probe"])
    report: dict[str, Any] = json.loads(harness.assert_ok(proc))
    return report


@pytest.fixture(scope="module")
def unit_policy() -> Policy:
    return read_policy(UNIT.read_text())


def test_libusb_starts_in_the_shipped_sandbox(unit_policy: Policy) -> None:
    report = probe(unit_policy)
    assert report["libusb_init"] == 0
    assert report["libusb_devices"] >= 0  # the list libuldaq's inventory walks


def test_af_unix_alone_makes_libusb_init_fail() -> None:
    text = with_setting(UNIT.read_text(), "RestrictAddressFamilies", "AF_UNIX")
    assert probe(read_policy(text))["libusb_init"] == LIBUSB_ERROR_OTHER


def test_the_sandbox_keeps_what_the_loop_and_ctypes_need(unit_policy: Policy) -> None:
    report = probe(unit_policy)
    # EINVAL: the call reached the kernel (the probe's arguments are invalid on purpose)
    assert report["sched_setscheduler"] == "EINVAL"
    assert report["mlockall"] == "EINVAL"
    assert report["callback_calls"] >= 1  # a libffi closure under MemoryDenyWriteExecute


def test_the_emulation_enforces_each_restriction(unit_policy: Policy) -> None:
    free = probe(NO_SANDBOX)
    confined = probe(unit_policy)
    assert (free["setgroups"], confined["setgroups"]) == ("EINVAL", "EPERM")
    assert (free["write_exec_mmap"], confined["write_exec_mmap"]) == ("ok", "EPERM")
    assert (free["inet_socket"], confined["inet_socket"]) == ("ok", "EAFNOSUPPORT")


@pytest.mark.parametrize(
    "filters",
    [
        ["@system-service", "~@privileged @resources @memlock"],  # an allow list, reduced
        ["~@resources @memlock"],  # a deny list
    ],
)
def test_the_probe_would_see_the_loop_s_calls_refused(filters: list[str]) -> None:
    text = with_setting(UNIT.read_text(), "SystemCallFilter", *filters)
    report = probe(read_policy(text))
    assert (report["sched_setscheduler"], report["mlockall"]) == ("EPERM", "EPERM")


def test_without_an_error_number_a_refused_call_kills_the_process() -> None:
    text = with_setting(UNIT.read_text(), "SystemCallFilter", "~@resources")
    policy = read_policy(with_setting(text, "SystemCallErrorNumber"))
    proc = run_confined(policy, [sys.executable, "-m", "tests.sandbox.probe"])
    assert proc.returncode == -signal.SIGSYS, proc.stderr


def test_a_deny_list_of_families_is_applied_too() -> None:
    text = with_setting(UNIT.read_text(), "RestrictAddressFamilies", "~AF_NETLINK")
    assert probe(read_policy(text))["libusb_init"] == LIBUSB_ERROR_OTHER


RT_CHILD = """
import json
from prctl.runner.rt import realtime
with realtime(40) as report:
    print(json.dumps(report.as_dict()))
"""


def test_the_loop_gets_the_same_real_time_settings_inside(unit_policy: Policy) -> None:
    # Compared with the same child outside: what this machine's privileges allow is
    # not the sandbox's business, what the sandbox takes away is.
    argv = [sys.executable, "-c", RT_CHILD]
    inside = json.loads(harness.assert_ok(run_confined(unit_policy, argv)))
    outside = json.loads(harness.assert_ok(run_confined(NO_SANDBOX, argv)))
    assert inside == outside


def test_the_uldaq_backend_opens_and_zeroes_in_the_sandbox(
    unit_policy: Policy, tmp_path: Path
) -> None:
    log = tmp_path / "calls.log"
    env = {k: v for k, v in os.environ.items() if not k.startswith("FAKE_ULDAQ_")}
    env["LD_LIBRARY_PATH"] = str(harness.build())
    env["FAKE_ULDAQ_LOG"] = str(log)
    argv = [sys.executable, "-m", "prctl", "zero", "--board", f"uldaq://{SERIAL}"]
    out = harness.assert_ok(run_confined(unit_policy, argv, env))
    assert "every D/A output at 0 V" in out
    calls = log.read_text().splitlines()
    assert calls[0] == f"ulConnectDaqDevice {SERIAL} -> 0"
    assert any(c.startswith(f"ulAOutArray {SERIAL} ") and c.endswith("-> 0") for c in calls)


def test_the_serial_backend_opens_and_zeroes_in_the_sandbox(unit_policy: Policy) -> None:
    # pyserial's open and its termios and modem-line ioctls, on the emulator's pty
    with SerialEmulator(load_rig("prototype"), MonotonicClock()) as emulator:
        url = f"serial://{emulator.path}?timeout=200ms"
        argv = [sys.executable, "-m", "prctl", "zero", "--board", url]
        out = harness.assert_ok(run_confined(unit_policy, argv))
        # the whole session came through: hello, watchdog set-up, the zeroing writes
        assert emulator.answered["HelloRequest"] == 1
        assert emulator.answered["ZeroRequest"] >= 1
        assert emulator.outputs == (0.0, 0.0)
    assert "every D/A output at 0 V" in out


def test_the_unit_is_read_as_systemd_reads_it(unit_policy: Policy) -> None:
    families = frozenset({str(socket.AF_UNIX), str(socket.AF_NETLINK)})
    assert unit_policy.families == Listed(True, families)
    assert unit_policy.syscalls is not None and unit_policy.syscalls.allow
    allowed = unit_policy.syscalls.names
    assert {"execve", "ioctl", "mlockall", "sched_setscheduler", "socket"} <= allowed
    assert not {"setuid", "chroot", "setrlimit", "sched_setaffinity"} & allowed
    assert unit_policy.syscall_errno == errno.EPERM
    assert unit_policy.deny_write_execute and unit_policy.private_network


@pytest.mark.parametrize(
    ("values", "expected"),
    [
        (["a b", "c"], Listed(True, frozenset("abc"))),
        (["a b", "~b"], Listed(True, frozenset("a"))),
        (["~a b", "~c", "b"], Listed(False, frozenset("ac"))),
        (["a", "", "~b"], Listed(False, frozenset("b"))),
        ([""], None),
    ],
)
def test_list_settings_merge_as_in_systemd(values: list[str], expected: Listed | None) -> None:
    assert merge_list(values) == expected
