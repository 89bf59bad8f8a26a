"""The serial bridge's real firmware on a simulated ATmega328P, on a pseudo-terminal.

Builds hal/serial-bridge/simavr/ (the simulated board and the firmware, with make),
prints the pty's path, then runs until interrupted, the simulated rig behind its
converters (prctl.boards.serial.simavr):

    python scripts/simavr_board.py --rig prototype &
    prctl run --rig RIG --board serial:///dev/pts/N --yes

where RIG says `daq.ai_bits = 10`, as for the real bridge. Every latched D/A word is
logged with its simulated time (`--log`, and `--trace` for every UART byte).
"""

from __future__ import annotations

import argparse
import signal
import subprocess
import sys
import tempfile
from pathlib import Path
from types import FrameType

from prctl.boards.serial.simavr import SimulatedBridge
from prctl.config import load_rig
from prctl.errors import PrctlError
from serial_emulator import add_rig_arguments, sim_url_of

SIMAVR = Path(__file__).resolve().parents[1] / "hal" / "serial-bridge" / "simavr"
PROGRAM = SIMAVR / "build" / "serial-bridge-sim"
FIRMWARE = SIMAVR.parent / "firmware" / "build" / "serial-bridge.elf"


def _stop(_signum: int, _frame: FrameType | None) -> None:
    raise KeyboardInterrupt


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    add_rig_arguments(parser)
    parser.add_argument("--log", type=Path, help="the D/A log (default: a new temporary file)")
    parser.add_argument("--trace", action="store_true", help="log every UART byte too")
    args = parser.parse_args()
    sim_url = sim_url_of(args)
    make = subprocess.run(["make", "-s", "-C", str(SIMAVR)], capture_output=True, text=True)
    if make.returncode != 0:
        print(f"error: building {SIMAVR} failed (see its README.md):", file=sys.stderr)
        print(make.stdout + make.stderr, file=sys.stderr)
        return 2
    log = args.log or Path(tempfile.mkdtemp(prefix="simavr-board-")) / "dac.log"
    signal.signal(signal.SIGTERM, _stop)
    try:
        bridge = SimulatedBridge(load_rig(args.rig), PROGRAM, FIRMWARE, log, sim_url, args.trace)
    except PrctlError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(bridge.path, flush=True)
    print(f"note: D/A words latched are logged in {log}", file=sys.stderr)
    try:
        bridge.wait()
    except KeyboardInterrupt:
        pass
    finally:
        code = bridge.stop()
    return 0 if code == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
