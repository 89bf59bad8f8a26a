"""A minimal ctypes binding to libseccomp, enough to rebuild systemd's filters.

systemd turns `SystemCallFilter=`, `RestrictAddressFamilies=` and
`MemoryDenyWriteExecute=` into seccomp filters, each loaded on its own; the kernel runs
them all and the strictest answer wins. This binding builds the same kind of filter so
that a test can run the real driver stack under it without systemd. Only the calls the
emulation needs are bound; `seccomp_rule_add_array` is used rather than the variadic
`seccomp_rule_add`, which ctypes cannot pass structures to.
"""

from __future__ import annotations

import ctypes
import functools
from collections.abc import Iterable
from dataclasses import dataclass

LIBRARY = "libseccomp.so.2"

ACT_ALLOW = 0x7FFF0000
#: the whole process dies with SIGSYS: systemd's answer without SystemCallErrorNumber=
ACT_KILL_PROCESS = 0x80000000

CMP_LT = 2
CMP_EQ = 4
CMP_GT = 6
CMP_MASKED_EQ = 7


def act_errno(number: int) -> int:
    """The action that fails a call with `number` (an errno value) instead of running it."""
    return 0x00050000 | (number & 0xFFFF)


@dataclass(frozen=True)
class ArgCmp:
    """A condition on one argument of a call: `arg` (0-based) compared by `op`."""

    arg: int
    op: int
    datum_a: int
    datum_b: int = 0


class _ArgCmp(ctypes.Structure):
    _fields_ = (
        ("arg", ctypes.c_uint),
        ("op", ctypes.c_int),
        ("datum_a", ctypes.c_uint64),
        ("datum_b", ctypes.c_uint64),
    )


@functools.cache
def _library() -> ctypes.CDLL:
    lib = ctypes.CDLL(LIBRARY, use_errno=True)
    lib.seccomp_init.argtypes = [ctypes.c_uint32]
    lib.seccomp_init.restype = ctypes.c_void_p
    lib.seccomp_rule_add_array.argtypes = [
        ctypes.c_void_p,
        ctypes.c_uint32,
        ctypes.c_int,
        ctypes.c_uint,
        ctypes.POINTER(_ArgCmp),
    ]
    lib.seccomp_rule_add_array.restype = ctypes.c_int
    lib.seccomp_syscall_resolve_name.argtypes = [ctypes.c_char_p]
    lib.seccomp_syscall_resolve_name.restype = ctypes.c_int
    lib.seccomp_load.argtypes = [ctypes.c_void_p]
    lib.seccomp_load.restype = ctypes.c_int
    lib.seccomp_release.argtypes = [ctypes.c_void_p]
    lib.seccomp_release.restype = None
    return lib


def syscall_number(name: str) -> int | None:
    """The native number of system call `name`, or None where this architecture has none."""
    number: int = _library().seccomp_syscall_resolve_name(name.encode())
    return number if number >= 0 else None


class Filter:
    """One seccomp filter for the native architecture only, loaded into this process.

    A call made through another ABI (i386 or x32 on x86-64) matches no architecture of
    the filter and kills the thread: that is `SystemCallArchitectures=native`.
    libseccomp also sets no_new_privs before loading, as `NoNewPrivileges=yes` does.
    """

    def __init__(self, default_action: int) -> None:
        self._lib = _library()
        self._ctx = self._lib.seccomp_init(default_action)
        if not self._ctx:
            raise OSError("seccomp_init failed")

    def add(self, action: int, syscall: str, conditions: Iterable[ArgCmp] = ()) -> None:
        """Answer `syscall` with `action` (when `conditions` all hold); unknown names are skipped.

        systemd skips the names this architecture lacks in the same way.
        """
        number = syscall_number(syscall)
        if number is None:
            return
        cmps = [_ArgCmp(c.arg, c.op, c.datum_a, c.datum_b) for c in conditions]
        array = (_ArgCmp * len(cmps))(*cmps)
        rc = self._lib.seccomp_rule_add_array(self._ctx, action, number, len(cmps), array)
        if rc < 0:
            raise OSError(-rc, f"seccomp_rule_add_array({syscall}) failed")

    def load(self) -> None:
        """Install the filter into the calling process (inherited over fork and execve)."""
        try:
            rc = self._lib.seccomp_load(self._ctx)
            if rc < 0:
                raise OSError(-rc, "seccomp_load failed")
        finally:
            self._lib.seccomp_release(self._ctx)
