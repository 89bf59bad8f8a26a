"""Lateness and overruns of the real-time loop on the simulator, on a loaded machine, as JSON.

Each move goes through `prctl.runner.run_move` on `sim://` in real time (MonotonicClock),
the rig's own move time unless `--ticks`: the same loop, board calls, safety checks,
sample writer thread and record as `prctl run`. Every variant runs while `--busy`
processes (`while True: pass`, two by default: both cores of the lab PC) compete for
the CPU, and the variants take turns move by move, so that a slow minute of a shared
machine falls on all of them alike:

- `terminal_view`: the loop at SCHED_FIFO `--rt-priority` (40, prctl's default) with
  mlockall, its live view drawn by rich four times a second on a pseudo-terminal (read
  by a `cat` process), as an operator's `prctl run` shows it;
- `log_view`: the same with stdout not a terminal (a line a second, as under systemd);
- `no_view`: no view at all: what the two views cost the loop is the difference;
- `baseline`: no move, only the clock's sleep to each period's deadline under the same
  real-time settings, as many periods as a move: the floor this machine sets (on a
  virtual machine the hypervisor takes the CPU from under any priority; the CPU time it
  took, from /proc/stat, is printed), and where rt-tests is installed, `cyclictest` in
  C at the same priority for as many periods (`cyclictest_max_ms`);
- `unprivileged`: `log_view`'s moves as user `nobody` (`runuser`), who may have neither
  priority nor mlockall, as `prctl run` runs for an operator whose group has no
  real-time grant: the request is refused and recorded, the loop runs at normal
  priority. Its run directories are under /tmp, writable by nobody.

For each: the moves' statuses and the number aborted; lateness p99 and max over all
the ticks of all its moves (`lateness_p99_ms`, `lateness_max_ms`), the worst single
move's p99 beside it, the overruns, and the I/O figures.
"""

from __future__ import annotations

import argparse
import fcntl
import json
import os
import shutil
import struct
import subprocess
import sys
import sysconfig
import tempfile
import termios
import time
from collections.abc import Iterator
from contextlib import ExitStack, contextmanager
from pathlib import Path
from typing import Any, TextIO

import numpy as np

from prctl.boards.registry import open_board
from prctl.clock import MonotonicClock
from prctl.config import load_rig
from prctl.runner import MoveOptions, Target, run_move
from prctl.runner.rt import DEFAULT_PRIORITY, realtime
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


@contextmanager
def terminal() -> Iterator[TextIO]:
    """A pseudo-terminal's far end to draw on, 80 x 24, its output read by `cat`."""
    controller, far_end = os.openpty()
    fcntl.ioctl(far_end, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 80, 0, 0))
    # cat stops with EIO when the far end closes: not news
    reader = subprocess.Popen(
        ["cat"], stdin=controller, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )
    try:
        with os.fdopen(far_end, "w") as out:
            yield out
    finally:
        reader.kill()
        reader.wait()
        os.close(controller)


@contextmanager
def view(kind: str) -> Iterator[LiveView | None]:
    if kind == "no_view":
        yield None
        return
    with ExitStack() as stack:
        if kind == "terminal_view":
            out = stack.enter_context(terminal())
        else:
            out = stack.enter_context(Path(os.devnull).open("w"))
        yield stack.enter_context(LiveView(out, interactive=kind == "terminal_view"))


def one_move(args: argparse.Namespace, kind: str) -> Any:
    """A move's meta.json, with its ticks' lateness under `lateness_s`."""
    rig = load_rig(args.rig)
    clock = MonotonicClock(args.spin_us * 1e-6)
    move_time = None if args.ticks is None else args.ticks * rig.control.period
    with (
        tempfile.TemporaryDirectory() as runs,
        view(kind) as live,
        open_board("sim://", rig, clock) as board,
    ):
        options = MoveOptions(
            move_time=move_time,
            rt_priority=args.rt_priority,
            runs_dir=Path(runs),
            board_url="sim://",
            helper_threads=() if live is None else (live.native_id,),
        )
        target = Target(0.1378 * INCH, 0.1378 * INCH)
        progress = None if live is None else live.update
        result = run_move(rig, board, clock, target, options, progress=progress)
        rows = np.genfromtxt(result.run_dir / "samples.csv", delimiter=",", names=True)
    return result.meta | {"lateness_s": rows["lateness_s"].tolist()}


def bare_periods(args: argparse.Namespace, periods: int) -> list[float]:
    """The lateness of each of `periods` wake-ups of the clock alone, under `realtime`."""
    clock = MonotonicClock(args.spin_us * 1e-6)
    period = load_rig(args.rig).control.period
    lateness = []
    with realtime(args.rt_priority):
        deadline = clock.now() + period
        for _ in range(periods):
            clock.sleep_until(deadline)
            lateness.append(clock.now() - deadline)
            deadline += period
    return lateness


def cyclictest_max_ms(args: argparse.Namespace, periods: int) -> float | None:
    """cyclictest's worst wake-up over `periods` periods at the loop's priority, or None
    without rt-tests."""
    if shutil.which("cyclictest") is None:
        return None
    period_us = round(load_rig(args.rig).control.period * 1e6)
    command = ["cyclictest", "-q", "-m", "-p", str(args.rt_priority), "-i", str(period_us)]
    done = subprocess.run(
        [*command, "-l", str(periods)], capture_output=True, text=True, check=True
    )
    # e.g. "T: 0 ( 1234) P:40 I:10000 C:   4610 Min:     17 Act:   49 Avg:   49 Max:    6911"
    return (
        max(int(line.rsplit("Max:", 1)[1]) for line in done.stdout.splitlines() if "Max:" in line)
        / 1e3
    )


def steal_s() -> float:
    """CPU time the hypervisor has taken from this machine since boot (/proc/stat)."""
    fields = Path("/proc/stat").read_text().split("\n", 1)[0].split()
    steal = int(fields[8]) if len(fields) > 8 else 0
    return steal / os.sysconf("SC_CLK_TCK")


def pooled(lateness: list[float]) -> dict[str, float]:
    """p99 and max over many moves' ticks, p99 taken as each record takes its own
    (`prctl.runner.stats`: interpolated)."""
    values = np.array(lateness)
    return {
        "lateness_p99_ms": float(np.percentile(values, 99)) * 1e3,
        "lateness_max_ms": float(values.max()) * 1e3,
    }


def figures(metas: list[Any]) -> dict[str, Any]:
    """The figures over all of a variant's moves."""
    timing = [meta["timing"] for meta in metas]

    def worst(key: str) -> float:
        return float(max(t[key] for t in timing if t.get(key) is not None))

    rt = metas[0]["rt"]
    ticks = pooled([x for meta in metas for x in meta["lateness_s"]])
    return {
        "moves": len(metas),
        "statuses": [meta["status"] for meta in metas],
        "aborted": sum(meta["status"] != "completed" for meta in metas),
        "reasons": sorted({meta["reason"] for meta in metas if meta["reason"]}),
        "lateness_p99_ms": ticks["lateness_p99_ms"],
        # the wake-up that ended an aborted move has no sample; its record has it
        "lateness_max_ms": max(ticks["lateness_max_ms"], worst("lateness_max_s") * 1e3),
        "worst_move_lateness_p99_ms": worst("lateness_p99_s") * 1e3,
        "overruns": sum(t["overruns"] for t in timing),
        "skipped_periods": sum(t["skipped_periods"] for t in timing),
        "read_p99_ms": worst("read_p99_s") * 1e3,
        "write_p99_ms": worst("write_p99_s") * 1e3,
        "sched_policy": rt["sched_policy"],
        "sched_error": rt["sched_error"],
        "mlockall": rt["mlockall"],
        "mlockall_error": rt["mlockall_error"],
    }


def in_turns(args: argparse.Namespace, kinds: tuple[str, ...]) -> dict[str, Any]:
    """`args.moves` moves of each kind, in turns, and as many bare periods after each."""
    metas: dict[str, list[Any]] = {kind: [] for kind in kinds}
    bare: list[float] = []
    stolen_from = steal_s()
    for _ in range(args.moves):
        for kind in kinds:
            metas[kind].append(one_move(args, kind))
        if args.baseline:
            bare += bare_periods(args, metas[kinds[0]][-1]["timing"]["ticks"])
    results: dict[str, Any] = {kind: figures(metas[kind]) for kind in kinds}
    if args.baseline:
        over = sum(x > 0.002 for x in bare)
        c_max = cyclictest_max_ms(args, len(bare))
        results["baseline"] = {
            "periods": len(bare),
            **pooled(bare),
            "over_2ms": over,
            "cyclictest_max_ms": c_max,
        }
    results["stolen_s"] = steal_s() - stolen_from
    return results


def as_nobody(args: argparse.Namespace) -> dict[str, Any]:
    """This script's scenario run by user nobody, whose interpreter must be one nobody
    may execute (a venv's may sit under /root): the system's of the same version."""
    python = args.nobody_python or f"/usr/bin/python{sys.version_info[0]}.{sys.version_info[1]}"
    path = f"{SRC}{os.pathsep}{sysconfig.get_paths()['purelib']}"
    command = ["runuser", "-u", "nobody", "--", "env", f"PYTHONPATH={path}", python]
    command += [str(Path(__file__).resolve()), "--worker", "--rig", args.rig, "--no-baseline"]
    command += ["--moves", str(args.moves), "--spin-us", str(args.spin_us)]
    command += ["--rt-priority", str(args.rt_priority)]
    if args.ticks is not None:
        command += ["--ticks", str(args.ticks)]
    done = subprocess.run(command, capture_output=True, text=True, cwd="/tmp", check=True)
    result: dict[str, Any] = json.loads(done.stdout)["log_view"]
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--moves", type=int, default=10, help="moves per variant")
    parser.add_argument("--ticks", type=int, default=None, help="table periods per move")
    parser.add_argument("--rig", default="prototype")
    parser.add_argument("--busy", type=int, default=2, help="busy processes during the moves")
    parser.add_argument("--spin-us", type=float, default=MonotonicClock().spin_s * 1e6)
    parser.add_argument("--rt-priority", type=int, default=DEFAULT_PRIORITY)
    parser.add_argument("--nobody-python", help="an interpreter user nobody may run")
    parser.add_argument("--no-baseline", dest="baseline", action="store_false")
    parser.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker:
        print(json.dumps(in_turns(args, ("log_view",))))
        return
    with busy_processes(args.busy):
        results = in_turns(args, ("terminal_view", "log_view", "no_view"))
        results["unprivileged"] = as_nobody(args)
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
