"""Board-paced against host-paced playback when the host is stopped mid-move, as JSON lines.

Each case is one real-time `prctl run` of the prototype's default move, SIGSTOPped for
`--stall` seconds `--at` seconds into it, then SIGCONTed; a board-paced case is also
compared with the same move unstalled (in virtual time on sim://, on the board's clock).
Per case it prints the outcome, whether the D/A samples equal the unstalled move's, the
landing (A/D counts off the planned end) and its difference from the unstalled one, the
rows recorded against those planned, and the lateness: the polls' for board pacing,
the loop's ticks' for host pacing (p50/p99/max). `--board URL` adds cases (a uldaq://
board, with the libuldaq double in its environment); `--calm` runs the move unstalled.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

PRCTL = [sys.executable, "-m", "prctl", "run", "--rig", "prototype", "--yes"]
#: the cases run by default: (label, board URL, --pacing)
CASES = (
    ("sim board-paced", "sim://?pacing=board", "board"),
    ("sim host-paced", "sim://", "host"),
)


def run(
    runs: Path, board: str, pacing: str, extra: list[str], stall: tuple[float, float] | None
) -> Path:
    """One `prctl run`; `stall` = (at_s, for_s) stops it mid-move. Its run directory."""
    runs.mkdir(parents=True)
    command = [*PRCTL, "--board", board, "--pacing", pacing, "--runs-dir", str(runs), *extra]
    proc = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if stall is not None:
        while not list(runs.glob("*/meta.json")):
            time.sleep(0.005)
        time.sleep(stall[0])
        os.kill(proc.pid, signal.SIGSTOP)
        time.sleep(stall[1])
        os.kill(proc.pid, signal.SIGCONT)
    proc.communicate(timeout=120)
    (run_dir,) = runs.iterdir()
    return run_dir


def columns(run_dir: Path) -> dict[str, np.ndarray[Any, Any]]:
    lines = (run_dir / "samples.csv").read_text().splitlines()
    header = lines[0].split(",")
    rows = [line.split(",") for line in lines[1:]]
    return {
        name: np.array([row[i] for row in rows], dtype=float)
        for i, name in enumerate(header)
        if name != "phase"
    }


def figures(run_dir: Path, calm: Path | None) -> dict[str, Any]:
    meta = json.loads((run_dir / "meta.json").read_text())
    timing, pacing = meta["timing"], meta.get("pacing", {})
    late = "poll_lateness" if pacing.get("used") == "board" else "lateness"
    source = pacing if late == "poll_lateness" else timing
    out: dict[str, Any] = {
        "status": meta["status"],
        "reason": meta["reason"],
        "pacing": pacing.get("used"),
        "rate_hz": pacing.get("rate_hz"),
        "rows": timing["ticks"],
        "rows_planned": timing["table_ticks"] + timing["settle_ticks"],
        "overruns": timing.get("overruns"),
        "landing_counts": meta.get("error_counts"),
        "lateness_of": "polls" if late == "poll_lateness" else "ticks",
        **{f"lateness_{p}_ms": _ms(source.get(f"{late}_{p}_s")) for p in ("p50", "p99", "max")},
    }
    if calm is not None:
        mine, theirs = columns(run_dir), columns(calm)
        same = len(mine["k"]) == len(theirs["k"]) and all(
            np.array_equal(mine[c], theirs[c]) for c in ("ao0_v", "ao1_v")
        )
        out["da_identical_to_unstalled"] = same
        calm_counts = json.loads((calm / "meta.json").read_text()).get("error_counts")
        if calm_counts and out["landing_counts"]:
            out["landing_diff_counts"] = {
                axis: abs(out["landing_counts"][axis] - calm_counts[axis])
                for axis in ("theta", "xoa")
            }
    return out


def _ms(seconds: float | None) -> float | None:
    return None if seconds is None else round(seconds * 1e3, 3)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--stall", type=float, default=0.15, help="SIGSTOP for (s)")
    parser.add_argument("--at", type=float, default=1.0, help="into the move (s)")
    parser.add_argument("--repeat", type=int, default=1)
    parser.add_argument("--board", action="append", default=[], help="another board-paced URL")
    parser.add_argument("--calm", action="store_true", help="no stall (the reference runs)")
    parser.add_argument("--rt-priority", default="10")
    args = parser.parse_args()
    cases = [*CASES, *((f"{url} board-paced", url, "board") for url in args.board)]
    stall = None if args.calm else (args.at, args.stall)
    rt = ["--rt-priority", args.rt_priority]
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        for i in range(args.repeat):
            for n, (label, url, pacing) in enumerate(cases):
                calm = None
                if pacing == "board":
                    virtual = url.startswith("sim:")
                    calm_args = ["--virtual-time"] if virtual else rt
                    calm = run(root / f"calm-{i}-{n}", url, pacing, calm_args, None)
                stalled = run(root / f"run-{i}-{n}", url, pacing, rt, stall)
                row = {"case": label, "stall_s": None if stall is None else args.stall}
                print(json.dumps(row | figures(stalled, calm)), flush=True)


if __name__ == "__main__":
    main()
