"""The README's serial-bridge command, as written, on a busy machine: how many moves complete.

Starts `scripts/serial_emulator.py --rig prototype` as the README does, then runs
`prctl run --rig prototype --board serial:///dev/pts/N --yes` `--moves` times (a fresh
runs dir each, so the command is the README's but for `--runs-dir`) while `--busy`
processes (`while True: pass`, one by default) compete for the CPU. Prints, as JSON,
each move's exit code, status and reason, the reply timeout measured at open, the
EXCHANGEs the backend sent again because a reply was late (`board_counts`), the loop's
overruns and its latest wake-up.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

from bench_loop import busy_processes
from bench_serial import emulated

PRCTL = Path(sys.executable).with_name("prctl")


def one_move(path: str) -> dict[str, Any]:
    with tempfile.TemporaryDirectory() as runs:
        command = [str(PRCTL), "run", "--rig", "prototype", "--board", f"serial://{path}"]
        done = subprocess.run(
            [*command, "--yes", "--runs-dir", runs], capture_output=True, text=True, check=False
        )
        metas = list(Path(runs).glob("*/meta.json"))
        figures: dict[str, Any] = {"exit": done.returncode}
        if not metas:  # refused or failed before the record (the start pose's reads)
            return figures | {"error": done.stderr.strip().splitlines()[-1:]}
        meta = json.loads(metas[0].read_text())
    timing = meta["timing"]
    return figures | {
        "status": meta["status"],
        "reason": meta["reason"],
        "reply_timeout_ms": meta["board_info"]["reply_timeout_s"] * 1e3,
        "board_counts": meta.get("board_counts"),
        "overruns": timing["overruns"],
        "lateness_max_ms": timing["lateness_max_s"] * 1e3,
        "sched_policy": meta["rt"]["sched_policy"],
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--moves", type=int, default=3)
    parser.add_argument("--busy", type=int, default=1, help="busy processes during the moves")
    args = parser.parse_args()
    with busy_processes(args.busy), emulated("prototype") as path:
        moves = [one_move(path) for _ in range(args.moves)]
    completed = sum(m.get("status") == "completed" for m in moves)
    report = {"busy_processes": args.busy, "completed": completed, "moves": moves}
    print(json.dumps(report, indent=2))


if __name__ == "__main__":
    main()
