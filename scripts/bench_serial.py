"""The serial:// backend's call times over the emulator's pty, as JSON.

The emulator runs as `scripts/serial_emulator.py` in its own process, so the figures
are the backend's and the pty's cost, not a real bridge's (which adds the wire time,
0.76 ms per exchange at 1 Mbaud, and USB latency). Each tick is `read_inputs` then
`write_outputs`, one EXCHANGE each, paced at the rig's period; `open_s` is HELLO,
SET_WATCHDOG and ZERO after the port opens.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

from prctl.boards import open_board
from prctl.clock import MonotonicClock
from prctl.config import load_rig

EMULATOR = Path(__file__).with_name("serial_emulator.py")


def figures(times: list[float]) -> dict[str, float]:
    ordered = sorted(times)
    return {
        "p50_ms": ordered[len(ordered) // 2] * 1e3,
        "p99_ms": ordered[int(len(ordered) * 0.99)] * 1e3,
        "max_ms": ordered[-1] * 1e3,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--ticks", type=int, default=1000)
    parser.add_argument("--rig", default="prototype")
    args = parser.parse_args()
    rig = load_rig(args.rig)
    emulator = subprocess.Popen(
        [sys.executable, str(EMULATOR), "--rig", args.rig], stdout=subprocess.PIPE, text=True
    )
    try:
        assert emulator.stdout is not None
        path = emulator.stdout.readline().strip()
        clock = MonotonicClock()
        start = time.perf_counter()
        board = open_board(f"serial://{path}?timeout=100ms", rig, clock)
        opened = time.perf_counter() - start
        reads, writes, ticks = [], [], []
        period = rig.control.period
        deadline = clock.now() + period
        with board:
            for k in range(args.ticks):
                clock.sleep_until(deadline)
                t0 = time.perf_counter()
                board.read_inputs()
                t1 = time.perf_counter()
                board.write_outputs(0.5 if k % 100 < 50 else -0.5, 0.0)
                t2 = time.perf_counter()
                reads.append(t1 - t0)
                writes.append(t2 - t1)
                ticks.append(t2 - t0)
                deadline += period
    finally:
        emulator.terminate()
        emulator.wait()
    print(
        json.dumps(
            {
                "ticks": args.ticks,
                "open_s": opened,
                "read_inputs": figures(reads),
                "write_outputs": figures(writes),
                "tick_io": figures(ticks),
            },
            indent=2,
        )
    )


if __name__ == "__main__":
    main()
