"""A serial-bridge device on a pseudo-terminal, the simulated rig behind it.

Prints the pty's path, then answers until interrupted:

    python scripts/serial_emulator.py --rig prototype &
    prctl run --rig prototype --board serial:///dev/pts/N --yes

The plant follows the real clock, the only time line two processes share (see
prctl.boards.serial.emulator). A device answers within microseconds; an emulator that
waits behind other work for the CPU answers late and applies the host's commands late,
so it asks for SCHED_FIFO, one step above the loop's default, where it may (it says
so when refused, and runs on at normal priority).
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
from types import FrameType

from prctl.boards.serial.emulator import SerialEmulator
from prctl.clock import MonotonicClock
from prctl.config import load_rig
from prctl.errors import PrctlError
from prctl.runner.rt import DEFAULT_PRIORITY

PRIORITY = DEFAULT_PRIORITY + 1


def _real_time() -> None:
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(PRIORITY))
    except OSError as exc:
        print(
            f"note: SCHED_FIFO {PRIORITY} refused ({exc.strerror}): replies may be late on a "
            "busy machine; grant it as for prctl run (systemd/limits.d/prctl.conf)",
            file=sys.stderr,
        )


def _stop(_signum: int, _frame: FrameType | None) -> None:
    raise KeyboardInterrupt


def add_rig_arguments(parser: argparse.ArgumentParser) -> None:
    """The rig and the simulated board behind a device's converters."""
    parser.add_argument("--rig", required=True, help="a shipped rig name or a rig TOML path")
    parser.add_argument("--plant", help="a plant overlay (configs/plants/ name or a path)")
    parser.add_argument(
        "--sim",
        default="sim://",
        help="the simulated board behind the converters, e.g. sim://?noise=0.001&seed=2",
    )


def sim_url_of(args: argparse.Namespace) -> str:
    url: str = args.sim
    if args.plant:
        url += ("&" if "?" in url else "?") + f"plant={args.plant}"
    return url


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    add_rig_arguments(parser)
    args = parser.parse_args()
    sim_url = sim_url_of(args)
    try:
        emulator = SerialEmulator(load_rig(args.rig), MonotonicClock(), sim_url)
    except PrctlError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    signal.signal(signal.SIGTERM, _stop)
    _real_time()
    print(emulator.path, flush=True)
    try:
        emulator.serve()
    except KeyboardInterrupt:
        pass
    finally:
        emulator.stop()
    return 0


if __name__ == "__main__":
    sys.exit(main())
