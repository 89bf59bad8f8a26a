"""The serial:// backend's call times, over the emulator's pty or a real bridge, as JSON.

By default the emulator runs as `scripts/serial_emulator.py` in its own process, so the
figures are the backend's and the pty's cost, not a real bridge's (which adds the wire
time, 0.76 ms per exchange at 1 Mbaud, and USB latency). `--board serial:///dev/ttyACM0`
times the bridge on the lab PC instead, with the timeout and the retries it would move
with. Each tick is `read_inputs` then `write_outputs` of 0 V (a rig's motors stay still;
the exchange is as long whatever the codes), one EXCHANGE each, paced at the rig's
period; `open_s` is HELLO, SET_WATCHDOG and ZERO after the port opens, `reply_timeout_s`
and `round_trip_s` what it measured then, `board_counts` the requests the link sent
again or discarded.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from prctl.boards import open_board
from prctl.clock import MonotonicClock
from prctl.config import RigConfig, load_rig
from prctl.errors import PrctlError

EMULATOR = Path(__file__).with_name("serial_emulator.py")


def figures(times: list[float]) -> dict[str, float]:
    ordered = sorted(times)
    return {
        "p50_ms": ordered[len(ordered) // 2] * 1e3,
        "p99_ms": ordered[int(len(ordered) * 0.99)] * 1e3,
        "max_ms": ordered[-1] * 1e3,
    }


@contextmanager
def emulated(rig: str) -> Iterator[str]:
    """`scripts/serial_emulator.py --rig RIG` running, as the README starts it; its pty."""
    emulator = subprocess.Popen(
        [sys.executable, str(EMULATOR), "--rig", rig], stdout=subprocess.PIPE, text=True
    )
    try:
        assert emulator.stdout is not None
        yield emulator.stdout.readline().strip()
    finally:
        emulator.terminate()
        emulator.wait()


def measure(url: str, rig: RigConfig, ticks: int) -> dict[str, object]:
    clock = MonotonicClock()
    start = time.perf_counter()
    board = open_board(url, rig, clock)
    opened = time.perf_counter() - start
    reads, writes, tick_io = [], [], []
    period = rig.control.period
    deadline = clock.now() + period
    with board:
        for _ in range(ticks):
            clock.sleep_until(deadline)
            t0 = time.perf_counter()
            board.read_inputs()
            t1 = time.perf_counter()
            board.write_outputs(0.0, 0.0)
            t2 = time.perf_counter()
            reads.append(t1 - t0)
            writes.append(t2 - t1)
            tick_io.append(t2 - t0)
            deadline += period
        counts = board.link_counts()
    return {
        "board": url,
        "ticks": ticks,
        "open_s": opened,
        "reply_timeout_s": board.info.reply_timeout_s,
        "round_trip_s": board.info.round_trip_s,
        "read_inputs": figures(reads),
        "write_outputs": figures(writes),
        "tick_io": figures(tick_io),
        "board_counts": counts,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--ticks", type=int, default=1000)
    parser.add_argument("--rig", default="prototype")
    parser.add_argument("--board", help="the board URL to time instead of the emulator's")
    args = parser.parse_args()
    rig = load_rig(args.rig)
    try:
        if args.board is not None:
            result = measure(args.board, rig, args.ticks)
        else:
            # with a generous timeout, so that the pty's stalls are timed, not retried
            with emulated(args.rig) as path:
                result = measure(f"serial://{path}?timeout=100ms", rig, args.ticks)
    except PrctlError as exc:
        sys.exit(f"bench_serial: {exc}")
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
