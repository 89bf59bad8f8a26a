"""Board-paced against host-paced playback when the host is stopped mid-move, as JSON lines.

Each case is one real-time `prctl run` of the prototype's default move, SIGSTOPped for
`--stall` seconds `--at` seconds into it, then SIGCONTed; a board-paced case is also
compared with the same move unstalled (in virtual time on sim://, on the board's clock).
Per case it prints the outcome, whether the D/A samples equal the unstalled move's, the
landing (A/D counts off the planned end) and its difference from the unstalled one, the
rows recorded against those planned, and the lateness: the polls' for board pacing,
the loop's ticks' for host pacing (p50/p99/max). `--uldaq-double` adds the same two
cases on `uldaq://` over the project's libuldaq double with its plant (one A/D scan per USB
packet, `FAKE_ULDAQ_AI_BURST=4`; the unstalled reference then runs in real time too);
`--board URL` adds a board-paced case on a board of your own; `--calm` runs unstalled.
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

from prctl.records.reader import load_run

PRCTL = [sys.executable, "-m", "prctl", "run", "--rig", "prototype", "--yes"]
#: the cases run by default: (label, board URL, --pacing, on the libuldaq double)
CASES = (
    ("sim board-paced", "sim://?pacing=board", "board", False),
    ("sim host-paced", "sim://", "host", False),
)
DOUBLE_CASES = (
    ("uldaq double board-paced", "uldaq://", "board", True),
    ("uldaq double host-paced", "uldaq://", "host", True),
)


def run(
    runs: Path,
    board: str,
    pacing: str,
    extra: list[str],
    stall: tuple[float, float] | None,
    double: bool = False,
) -> Path:
    """One `prctl run`; `stall` = (at_s, for_s) stops it mid-move; `double`: on the
    libuldaq double with a plant of its own. Its run directory."""
    if not double:
        return _run(runs, board, pacing, extra, stall, None)
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the tests' double
    from tests.doubles.libuldaq import harness

    with harness.plant_server(rig="prototype") as plant:
        env = harness.child_env({"FAKE_ULDAQ_AI_BURST": "4", **plant.env})
        return _run(runs, board, pacing, extra, stall, env)


def _run(
    runs: Path,
    board: str,
    pacing: str,
    extra: list[str],
    stall: tuple[float, float] | None,
    env: dict[str, str] | None,
) -> Path:
    runs.mkdir(parents=True)
    command = [*PRCTL, "--board", board, "--pacing", pacing, "--runs-dir", str(runs), *extra]
    proc = subprocess.Popen(
        command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env
    )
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
        mine, theirs = load_run(run_dir).samples, load_run(calm).samples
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
    parser.add_argument("--uldaq-double", action="store_true", help="add the uldaq:// cases")
    parser.add_argument("--calm", action="store_true", help="no stall (the reference runs)")
    parser.add_argument("--rt-priority", default="10")
    args = parser.parse_args()
    cases = [*CASES, *(DOUBLE_CASES if args.uldaq_double else ())]
    cases += [(f"{url} board-paced", url, "board", False) for url in args.board]
    stall = None if args.calm else (args.at, args.stall)
    rt = ["--rt-priority", args.rt_priority]
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        for i in range(args.repeat):
            for n, (label, url, pacing, double) in enumerate(cases):
                calm = None
                if pacing == "board":
                    virtual = url.startswith("sim:")
                    calm_args = ["--virtual-time"] if virtual else rt
                    calm = run(root / f"calm-{i}-{n}", url, pacing, calm_args, None, double)
                stalled = run(root / f"run-{i}-{n}", url, pacing, rt, stall, double)
                row = {"case": label, "stall_s": None if stall is None else args.stall}
                print(json.dumps(row | figures(stalled, calm)), flush=True)


if __name__ == "__main__":
    main()
