"""How long `prctl identify` takes on the simulated board, and where the time goes, as JSON.

In-process and in virtual time, per plant overlay: the experiment (both axes, board
`sim://?plant=PLANT&noise=0.002&seed=1`), then the fit of each axis. Figures: wall
seconds of the experiment and of each fit, the number of simulations each fit ran, and
their speed in simulated seconds per wall second, the identified values' error against
the overlay's effective values (those the rig's model needs, its R, Kt, Kb and D held) in
percent; also the whole command as a fresh process (imports, figures and
the rig file included). The issue's budget is 30 s for
both axes on this 2-core machine.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from prctl.boards.registry import open_board
from prctl.clock import VirtualClock
from prctl.config import load_rig
from prctl.identify.acceptance import effective_truth
from prctl.identify.excitation import AXES
from prctl.identify.experiment import run_experiment
from prctl.identify.fit import fit_axis
from prctl.identify.fit_inputs import fit_inputs
from prctl.records.reader import load_run
from prctl.runner import MoveOptions

PRCTL = (sys.executable, "-m", "prctl")
PLANTS = {"prototype-tables": "prototype", "model-tables": "model"}


def bench(plant: str, rig_name: str, runs: Path) -> dict[str, Any]:
    rig = load_rig(rig_name)
    truth = effective_truth(rig, plant)
    clock = VirtualClock()
    board = open_board(f"sim://?plant={plant}&noise=0.002&seed=1", rig, clock)
    start = time.perf_counter()
    try:
        result = run_experiment(rig, board, clock, AXES, MoveOptions(runs_dir=runs))
    finally:
        board.close()
    figures: dict[str, Any] = {"experiment_s": time.perf_counter() - start}
    record = load_run(result.run_dir)
    inputs = fit_inputs(rig, [record], AXES)
    plan = inputs.plan
    for axis in AXES:
        start = time.perf_counter()
        fit = fit_axis(
            rig, axis, plan[axis], inputs.keys, inputs.starts.get(axis), inputs.ramps[axis]
        )
        wall = time.perf_counter() - start
        simulated = sum(w.pot.size for w in plan[axis]) * rig.control.period * fit.simulations
        figures[axis] = {
            "fit_s": wall,
            "simulations": fit.simulations,
            "simulated_s_per_wall_s": simulated / wall,
            "rms_counts": fit.rms_counts,
            # against the overlay's effective values (the rig's R, Kt, Kb and D held)
            "error_pct": {
                key: 100.0 * (value / truth[axis][key] - 1.0) for key, value in fit.values.items()
            },
        }
    figures["total_s"] = figures["experiment_s"] + sum(figures[a]["fit_s"] for a in AXES)
    return figures


def command(plant: str, rig_name: str, runs: Path) -> float:
    start = time.perf_counter()
    board = f"sim://?plant={plant}&noise=0.002&seed=1"
    out = str(runs / "out.toml")
    subprocess.run(
        [
            *PRCTL,
            "identify",
            "--rig",
            rig_name,
            "--virtual-time",
            "--board",
            board,
            "--yes",
            "--write",
            out,
            "--runs-dir",
            str(runs),
        ],
        check=True,
        capture_output=True,
    )
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--plant", choices=sorted(PLANTS), action="append")
    args = parser.parse_args()
    report: dict[str, Any] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for plant in args.plant or list(PLANTS):
            runs = Path(tmp) / plant
            report[plant] = bench(plant, PLANTS[plant], runs / "in-process")
            report[plant]["command_s"] = command(plant, PLANTS[plant], runs / "command")
    print(json.dumps(report, indent=2))


if __name__ == "__main__":
    main()
