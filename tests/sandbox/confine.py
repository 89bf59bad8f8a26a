"""Launcher: apply a unit's seccomp restrictions and private network, then run the target.

    python -m tests.sandbox.confine POLICY_JSON PROGRAM [ARG...]

systemd installs its filters in the forked child just before `execve` of ExecStart, so
the service's whole life, the dynamic loader and the interpreter's start included, runs
under them; this launcher does the same. Each restriction is its own filter, built as
systemd 252 builds it (src/shared/seccomp-util.c): the kernel runs every filter and the
strictest answer wins, so their order does not matter except that the syscall filter
goes last (it may forbid loading further filters).
"""

from __future__ import annotations

import ctypes
import errno
import mmap
import os
import subprocess
import sys
from pathlib import Path

from tests.sandbox.policy import Listed, Policy
from tests.sandbox.seccomp import (
    ACT_ALLOW,
    ACT_KILL_PROCESS,
    CMP_EQ,
    CMP_GT,
    CMP_LT,
    CMP_MASKED_EQ,
    ArgCmp,
    Filter,
    act_errno,
)

ROOT = Path(__file__).parents[2]
CLONE_NEWNET = 0x40000000
SHM_EXEC = 0o100000


def private_network() -> None:
    """A network namespace of its own, as `PrivateNetwork=yes` gives the service."""
    libc = ctypes.CDLL(None, use_errno=True)
    if libc.unshare(CLONE_NEWNET) != 0:
        raise OSError(
            ctypes.get_errno(),
            "unshare(CLONE_NEWNET) for PrivateNetwork=yes needs CAP_SYS_ADMIN (root, as CI)",
        )


def address_families(families: Listed) -> Filter:
    """socket() of a family outside the list fails with EAFNOSUPPORT (socketpair() is free)."""
    refuse = act_errno(errno.EAFNOSUPPORT)
    numbers = sorted(int(n) for n in families.names)
    rules = Filter(ACT_ALLOW)
    if not families.allow:
        for number in numbers:
            rules.add(refuse, "socket", [ArgCmp(0, CMP_EQ, number)])
        return rules
    # systemd's allow list: below the lowest, above the highest, and every gap between
    rules.add(refuse, "socket", [ArgCmp(0, CMP_LT, numbers[0])])
    rules.add(refuse, "socket", [ArgCmp(0, CMP_GT, numbers[-1])])
    for number in range(numbers[0] + 1, numbers[-1]):
        if number not in numbers:
            rules.add(refuse, "socket", [ArgCmp(0, CMP_EQ, number)])
    return rules


def deny_write_execute() -> Filter:
    """No mapping both writable and executable, and none made executable afterwards."""
    refuse = act_errno(errno.EPERM)
    write_exec = mmap.PROT_WRITE | mmap.PROT_EXEC
    rules = Filter(ACT_ALLOW)
    rules.add(refuse, "mmap", [ArgCmp(2, CMP_MASKED_EQ, write_exec, write_exec)])
    for call in ("mprotect", "pkey_mprotect"):
        rules.add(refuse, call, [ArgCmp(2, CMP_MASKED_EQ, mmap.PROT_EXEC, mmap.PROT_EXEC)])
    rules.add(refuse, "shmat", [ArgCmp(2, CMP_MASKED_EQ, SHM_EXEC, SHM_EXEC)])
    return rules


def syscall_filter(syscalls: Listed, errno_number: int | None) -> Filter:
    refuse = ACT_KILL_PROCESS if errno_number is None else act_errno(errno_number)
    rules = Filter(refuse if syscalls.allow else ACT_ALLOW)
    for name in sorted(syscalls.names):
        rules.add(ACT_ALLOW if syscalls.allow else refuse, name)
    return rules


def confine(policy: Policy) -> None:
    """Apply `policy` to this process and everything it executes."""
    if policy.private_network:
        private_network()
    if policy.families is not None:
        address_families(policy.families).load()
    if policy.deny_write_execute:
        deny_write_execute().load()
    if policy.syscalls is not None:
        syscall_filter(policy.syscalls, policy.syscall_errno).load()


def run_confined(
    policy: Policy, argv: list[str], env: dict[str, str] | None = None, *, timeout: float = 60.0
) -> subprocess.CompletedProcess[str]:
    """Run `argv` (argv[0] a path) under `policy`, in the checkout; a failure is returned."""
    return subprocess.run(
        [sys.executable, "-m", "tests.sandbox.confine", policy.to_json(), *argv],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
        stdin=subprocess.DEVNULL,
        check=False,
    )


def main(argv: list[str]) -> None:
    if len(argv) < 3:
        sys.exit("usage: python -m tests.sandbox.confine POLICY_JSON PROGRAM [ARG...]")
    confine(Policy.from_json(argv[1]))
    os.execv(argv[2], argv[2:])


if __name__ == "__main__":
    main(sys.argv)
