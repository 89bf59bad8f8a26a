"""Lateness and overruns of the real-time loop on the simulator, on a loaded machine, as JSON.

Each scenario runs `--moves` moves (the rig's own move time unless `--ticks`) through
`prctl.runner.run_move` on `sim://` in real time (MonotonicClock): the same loop, board
calls, safety checks, sample writer thread and record as `prctl run`, with its live view
drawing to /dev/null from its own thread once a second, as it does when stdout is not a
terminal. Every scenario runs while `--busy` processes (`while True: pass`, two by
default: both cores of the lab PC) compete for the CPU:

- `fifo`: the loop at SCHED_FIFO `--rt-priority` (40, prctl's default) with mlockall;
- `unprivileged`: the same script as user `nobody` (`runuser`), who may have neither, so
  it runs as `prctl run` does for an operator whose group has no real-time grant: the
  request is refused and recorded, the loop runs at normal priority. Its run
  directories are under /tmp, writable by nobody.

Each scenario prints its moves' statuses, the number aborted, and the lateness p99 and
max over all its moves (the worst move's figure), beside the I/O figures.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import sysconfig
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
from prctl.runner.rt import DEFAULT_PRIORITY
from prctl.runner.view import LiveView

INCH = 0.0254
SPIN_UP_S = 0.5  # let the busy processes reach full speed before the moves
SRC = Path(__file__).resolve().parents[1] / "src"


@contextmanager
def busy_processes(n: int) -> Iterator[None]:
    hogs = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(n)]
    try:
        time.sleep(SPIN_UP_S)
        yield
    finally:
        for hog in hogs:
            hog.kill()
        for hog in hogs:
            hog.wait()


def one_move(rig_name: str, ticks: int | None, spin_s: float, priority: int | None) -> Any:
    rig = load_rig(rig_name)
    clock = MonotonicClock(spin_s)
    move_time = None if ticks is None else ticks * rig.control.period
    with (
        tempfile.TemporaryDirectory() as runs,
        Path(os.devnull).open("w") as null,
        LiveView(null, interactive=False) as view,
        open_board("sim://", rig, clock) as board,
    ):
        options = MoveOptions(
            move_time=move_time,
            rt_priority=priority,
            runs_dir=Path(runs),
            board_url="sim://",
            helper_threads=(view.native_id,),
        )
        target = Target(0.1378 * INCH, 0.1378 * INCH)
        return run_move(rig, board, clock, target, options, progress=view.update).meta


def scenario(args: argparse.Namespace) -> dict[str, Any]:
    """`args.moves` moves in this process; the figures over all of them."""
    metas = [
        one_move(args.rig, args.ticks, args.spin_us * 1e-6, args.rt_priority)
        for _ in range(args.moves)
    ]
    timing = [meta["timing"] for meta in metas]

    def worst(key: str) -> float:
        return float(max(t[key] for t in timing if t.get(key) is not None))

    rt = metas[0]["rt"]
    return {
        "moves": len(metas),
        "statuses": [meta["status"] for meta in metas],
        "aborted": sum(meta["status"] != "completed" for meta in metas),
        "reasons": sorted({meta["reason"] for meta in metas if meta["reason"]}),
        "lateness_p99_ms": worst("lateness_p99_s") * 1e3,
        "lateness_max_ms": worst("lateness_max_s") * 1e3,
        "overruns": sum(t["overruns"] for t in timing),
        "skipped_periods": sum(t["skipped_periods"] for t in timing),
        "read_p99_ms": worst("read_p99_s") * 1e3,
        "write_p99_ms": worst("write_p99_s") * 1e3,
        "sched_policy": rt["sched_policy"],
        "sched_error": rt["sched_error"],
        "mlockall": rt["mlockall"],
        "mlockall_error": rt["mlockall_error"],
    }


def as_nobody(args: argparse.Namespace) -> dict[str, Any]:
    """This script's scenario run by user nobody, whose interpreter must be one nobody
    may execute (a venv's may sit under /root): the system's of the same version."""
    python = args.nobody_python or f"/usr/bin/python{sys.version_info[0]}.{sys.version_info[1]}"
    path = f"{SRC}{os.pathsep}{sysconfig.get_paths()['purelib']}"
    command = ["runuser", "-u", "nobody", "--", "env", f"PYTHONPATH={path}", python]
    command += [str(Path(__file__).resolve()), "--worker", "--rig", args.rig]
    command += ["--moves", str(args.moves), "--spin-us", str(args.spin_us)]
    command += ["--rt-priority", str(args.rt_priority)]
    if args.ticks is not None:
        command += ["--ticks", str(args.ticks)]
    done = subprocess.run(command, capture_output=True, text=True, cwd="/tmp", check=True)
    figures: dict[str, Any] = json.loads(done.stdout)
    return figures


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--moves", type=int, default=10, help="moves per scenario")
    parser.add_argument("--ticks", type=int, default=None, help="table periods per move")
    parser.add_argument("--rig", default="prototype")
    parser.add_argument("--busy", type=int, default=2, help="busy processes during the moves")
    parser.add_argument("--spin-us", type=float, default=MonotonicClock().spin_s * 1e6)
    parser.add_argument("--rt-priority", type=int, default=DEFAULT_PRIORITY)
    parser.add_argument("--nobody-python", help="an interpreter user nobody may run")
    parser.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker:
        print(json.dumps(scenario(args)))
        return
    with busy_processes(args.busy):
        results = {"fifo": scenario(args), "unprivileged": as_nobody(args)}
    print(
        json.dumps(
            {
                "rig": args.rig,
                "busy_processes": args.busy,
                "cpus": os.cpu_count(),
                "rt_priority": args.rt_priority,
                "spin_us": args.spin_us,
                "scenarios": results,
            },
            indent=2,
        )
    )


if __name__ == "__main__":
    main()
