"""How long `prctl plot` and `prctl compare` take on the thesis's move, as JSON.

One virtual-time run of the prototype's move (x = y = 0.1378 in) is recorded into a
temporary directory; then, `--repeat` times each: building and saving every figure
in-process, the re-simulation against the same plant and against the printed motors,
and the two commands as fresh processes (their imports included). Figures are the
median and minimum wall time in seconds.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from prctl.config import with_plant
from prctl.figures.render import render_run, run_figures
from prctl.records.reader import load_run, record_rig
from prctl.replay import replay

PRCTL = [sys.executable, "-m", "prctl"]


def timed(action: Callable[[], Any], repeat: int) -> dict[str, float]:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        action()
        times.append(time.perf_counter() - start)
    return {"median_s": statistics.median(times), "min_s": min(times)}


def record(runs: Path) -> Path:
    move = ["run", "--rig", "prototype", "--x", "0.1378", "--y", "0.1378", "--yes"]
    done = subprocess.run(
        [*PRCTL, *move, "--virtual-time", "--runs-dir", str(runs)],
        check=True,
        capture_output=True,
        text=True,
    )
    return Path(done.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        run_dir = record(Path(tmp))
        rec = load_run(run_dir)
        model = record_rig(rec)
        tables = with_plant(model, "prototype-tables")
        out = Path(tmp) / "figures"
        figures = {
            "ticks": int(rec.samples["t_s"].size),
            "load_run": timed(lambda: load_run(run_dir), args.repeat),
            "build the 4 figures": timed(lambda: run_figures(rec), args.repeat),
            "render_run (build, 4 PNGs, index)": timed(lambda: render_run(rec, out), args.repeat),
            "replay, same plant": timed(lambda: replay(rec, model), args.repeat),
            "replay, prototype-tables": timed(lambda: replay(rec, tables), args.repeat),
            "prctl plot (process)": timed(
                lambda: subprocess.run(
                    [*PRCTL, "plot", str(run_dir)], check=True, capture_output=True
                ),
                args.repeat,
            ),
            "prctl compare (process)": timed(
                lambda: subprocess.run(
                    [*PRCTL, "compare", str(run_dir)], check=True, capture_output=True
                ),
                args.repeat,
            ),
        }
    print(json.dumps(figures, indent=2))


if __name__ == "__main__":
    main()
