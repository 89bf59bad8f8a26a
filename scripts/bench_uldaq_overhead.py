"""What the uldaq backend itself costs per tick: one read_inputs and one write_outputs.

Runs against the fake libuldaq (tests/doubles/libuldaq), whose calls return at once, so
the figures are prctl's and the uldaq wrapper's Python and ctypes overhead, to set
beside the ~1 ms a real single-point call takes over full-speed USB (docs/design.md §10). Prints
JSON (microseconds per call: median, p99, max). With --plant the fake's A/D is answered
by its plant server (tests/doubles/libuldaq/README.md), which adds its round trips and the
physics to each call: what a uldaq:// move on the double costs in CI.

    python scripts/bench_uldaq_overhead.py [--ticks N] [--plant]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tests.doubles.libuldaq import harness

CHILD = """
import json, statistics, time
from prctl.boards import open_board
from prctl.clock import MonotonicClock
from prctl.config import load_rig

def figures(samples):
    ordered = sorted(samples)
    return {
        "median_us": statistics.median(ordered) * 1e6,
        "p99_us": ordered[int(0.99 * (len(ordered) - 1))] * 1e6,
        "max_us": ordered[-1] * 1e6,
    }

reads, writes = [], []
with open_board("uldaq://", load_rig("prototype"), MonotonicClock()) as board:
    for k in range(TICKS):
        t0 = time.perf_counter()
        board.read_inputs()
        t1 = time.perf_counter()
        board.write_outputs(0.001 * (k % 100), -0.001 * (k % 100))
        writes.append(time.perf_counter() - t1)
        reads.append(t1 - t0)
print(json.dumps({"ticks": TICKS, "read_inputs (4 ulAIn)": figures(reads),
                  "write_outputs (1 ulAOutArray)": figures(writes)}, indent=2))
"""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--ticks", type=int, default=20000)
    parser.add_argument("--plant", action="store_true", help="A/D answered by the plant")
    args = parser.parse_args()
    code = CHILD.replace("TICKS", str(args.ticks))
    if not args.plant:
        print(harness.assert_ok(harness.run_python(code, {}, timeout=600)), end="")
        return
    with harness.plant_server(rig="prototype") as plant:
        print(harness.assert_ok(harness.run_python(code, plant.env, timeout=600)), end="")


if __name__ == "__main__":
    main()
