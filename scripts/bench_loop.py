"""Lateness and overruns of the real-time loop on the simulator, idle and loaded, as JSON.

Each scenario runs one move of `--ticks` table periods (plus the rig's settle) through
`prctl.runner.run_move` on `sim://` in real time (MonotonicClock): the same loop, board
calls, safety checks, sample writer thread and record as `prctl run`. "loaded" runs it
with one busy process per core (`os.cpu_count()` of them, killed after). With
`--rt-priority N` every scenario is also run with SCHED_FIFO N and mlockall.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from prctl.boards.registry import open_board
from prctl.clock import MonotonicClock
from prctl.config import load_rig
from prctl.runner import MoveOptions, Target, run_move

INCH = 0.0254
SPIN_UP_S = 0.5  # let the busy processes reach full speed before the move


@contextmanager
def busy_cores(n: int) -> Iterator[None]:
    hogs = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(n)]
    try:
        time.sleep(SPIN_UP_S)
        yield
    finally:
        for hog in hogs:
            hog.kill()
        for hog in hogs:
            hog.wait()


def scenario(rig_name: str, ticks: int, spin_s: float, rt_priority: int | None) -> dict[str, Any]:
    rig = load_rig(rig_name)
    clock = MonotonicClock(spin_s)
    with tempfile.TemporaryDirectory() as runs, open_board("sim://", rig, clock) as board:
        options = MoveOptions(
            move_time=ticks * rig.control.period,
            rt_priority=rt_priority,
            runs_dir=Path(runs),
            board_url="sim://",
        )
        result = run_move(rig, board, clock, Target(0.1378 * INCH, 0.1378 * INCH), options)
    meta = result.meta
    figures: dict[str, object] = dict(meta["timing"])  # the percentiles' keys: by pattern
    keys = ["ticks", "overruns", "skipped_periods"] + [
        f"{k}_{s}_s"
        for k in ("lateness", "read", "compute", "write")
        for s in ("p50", "p99", "max")
    ]
    return {
        "status": result.status,
        "reason": result.reason,
        **{key: figures[key] for key in keys},
        "sched_policy": meta["rt"]["sched_policy"],
        "sched_error": meta["rt"]["sched_error"],
        "mlockall": meta["rt"]["mlockall"],
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--ticks", type=int, default=2000, help="table periods per move")
    parser.add_argument("--rig", default="prototype")
    parser.add_argument("--spin-us", type=float, default=MonotonicClock().spin_s * 1e6)
    parser.add_argument("--rt-priority", type=int, default=None)
    args = parser.parse_args()
    priorities: list[int | None] = [None]
    if args.rt_priority is not None:
        priorities.append(args.rt_priority)
    results = []
    for load in ("idle", "loaded"):
        for priority in priorities:
            cores = os.cpu_count() or 1
            with busy_cores(cores if load == "loaded" else 0):
                figures = scenario(args.rig, args.ticks, args.spin_us * 1e-6, priority)
            results.append(
                {
                    "load": load,
                    "busy_processes": cores if load == "loaded" else 0,
                    "rt_priority": priority,
                    **figures,
                }
            )
    print(
        json.dumps(
            {
                "rig": args.rig,
                "spin_us": args.spin_us,
                "cpus": os.cpu_count(),
                "scenarios": results,
            },
            indent=2,
        )
    )


if __name__ == "__main__":
    main()
