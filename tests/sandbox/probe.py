"""Child: what the service's driver stack gets inside the sandbox, printed as one JSON object.

    python -m tests.sandbox.probe

Run under tests/sandbox/confine.py. Each figure answers one line of the unit:
`libusb_init` (RestrictAddressFamilies: libusb's hotplug monitor is a netlink socket),
a ctypes callback (MemoryDenyWriteExecute: libffi closures), and the real-time calls of
the loop (SystemCallFilter). The real-time calls are made with arguments the kernel
refuses with EINVAL before any permission check, so EINVAL proves the call got through
the filter, and EPERM that the filter stopped it, whatever this process's privileges.
"""

from __future__ import annotations

import ctypes
import errno
import json
import mmap
import socket
from collections.abc import Callable
from ctypes import byref
from os import SCHED_FIFO

LIBUSB = "libusb-1.0.so.0"
#: above any SCHED_FIFO priority (1-99): EINVAL once the call reaches the scheduler
BAD_PRIORITY = 1000
MAP_FAILED = 2**64 - 1
PAGE = mmap.PAGESIZE


def libusb() -> dict[str, int]:
    lib = ctypes.CDLL(LIBUSB)
    lib.libusb_init.argtypes = [ctypes.POINTER(ctypes.c_void_p)]
    lib.libusb_get_device_list.argtypes = [ctypes.c_void_p, ctypes.POINTER(ctypes.c_void_p)]
    lib.libusb_get_device_list.restype = ctypes.c_ssize_t
    lib.libusb_free_device_list.argtypes = [ctypes.c_void_p, ctypes.c_int]
    lib.libusb_exit.argtypes = [ctypes.c_void_p]
    context = ctypes.c_void_p()
    init = int(lib.libusb_init(ctypes.byref(context)))
    if init != 0:
        return {"libusb_init": init}
    devices = ctypes.c_void_p()
    count = int(lib.libusb_get_device_list(context, ctypes.byref(devices)))
    if count >= 0:
        lib.libusb_free_device_list(devices, 1)
    lib.libusb_exit(context)
    return {"libusb_init": init, "libusb_devices": count}


def callback() -> int:
    """A C-callable Python function, called from C (qsort): libffi must build a closure."""
    calls = 0

    def compare(_a: int | None, _b: int | None) -> int:
        nonlocal calls
        calls += 1
        return 0

    closure = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.c_void_p)(compare)
    items = (ctypes.c_int * 2)(2, 1)
    ctypes.CDLL(None).qsort(items, 2, ctypes.sizeof(ctypes.c_int), closure)
    return calls


def calls() -> dict[str, str]:
    """Each call's outcome: "ok" or its errno name."""
    libc = ctypes.CDLL(None, use_errno=True)
    libc.mmap.restype = ctypes.c_void_p
    libc.mmap.argtypes = [ctypes.c_void_p, ctypes.c_size_t, ctypes.c_int, ctypes.c_int]
    libc.mmap.argtypes += [ctypes.c_int, ctypes.c_long]
    param = ctypes.c_int(BAD_PRIORITY)
    write_exec = mmap.PROT_READ | mmap.PROT_WRITE | mmap.PROT_EXEC
    anonymous = mmap.MAP_PRIVATE | mmap.MAP_ANONYMOUS
    attempts: dict[str, Callable[[], bool]] = {
        "sched_setscheduler": lambda: libc.sched_setscheduler(0, SCHED_FIFO, byref(param)) == 0,
        "mlockall": lambda: libc.mlockall(0) == 0,  # no flags: EINVAL
        # a negative count is EINVAL before the kernel asks for CAP_SETGID (@privileged)
        "setgroups": lambda: libc.setgroups(-1, None) == 0,
        "write_exec_mmap": lambda: (
            libc.mmap(None, PAGE, write_exec, anonymous, -1, 0) not in (None, MAP_FAILED)
        ),
        "inet_socket": lambda: libc.socket(socket.AF_INET, socket.SOCK_DGRAM, 0) >= 0,
    }
    outcome: dict[str, str] = {}
    for name, attempt in attempts.items():
        ctypes.set_errno(0)
        outcome[name] = "ok" if attempt() else errno.errorcode.get(ctypes.get_errno(), "?")
    return outcome


def main() -> None:
    report: dict[str, object] = dict(libusb())
    report["callback_calls"] = callback()
    report.update(calls())
    print(json.dumps(report))


if __name__ == "__main__":
    main()
