"""`prctl identify` on motors the rig's config does not know (issue 27), as JSON.

The prototype's shipped rig, unchanged, on the simulated board playing another motor
(pot noise 1 mV, fixed seeds, virtual time): `prototype-a` (Table C.5) and two invented
swaps whose R and gearing differ from the rig's by factors of 0.3 to 3
(`tests/plants/swap-high-r.toml`, `swap-low-r.toml`). Per plant: identify's exit code
and wall seconds (the whole command, a fresh process); each fitted value against the
plant's true effective value (percent); the PID moves with the written rig at 8 set
points (A/D counts off the plan, per joint); the feedforward moves with the written rig
beside a table from the plant's true values (error per unit, percent). The same
computation as the slow test (`prctl.identify.acceptance`):

    python scripts/identify_unknown_motor.py [--plant PLANT]...
"""

from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path
from typing import Any

from prctl.config import load_rig
from prctl.identify.acceptance import (
    effective_truth,
    feedforward_moves,
    pid_moves,
    run_identify,
    value_errors,
    written_rig,
)

PLANTS = (
    "prototype-a",
    str(Path(__file__).resolve().parent.parent / "tests" / "plants" / "swap-high-r.toml"),
    str(Path(__file__).resolve().parent.parent / "tests" / "plants" / "swap-low-r.toml"),
)
RIG = "prototype"


def figures(plant: str, directory: Path) -> dict[str, Any]:
    rig = load_rig(RIG)
    identified = run_identify(RIG, plant, directory)
    report: dict[str, Any] = {
        "identify_exit": identified.returncode,
        "identify_s": round(identified.seconds, 1),
    }
    if identified.returncode != 0:
        report["stderr"] = identified.stderr.strip().splitlines()[-3:]
        return report
    found = written_rig(identified)
    truth, errors = effective_truth(rig, plant), value_errors(rig, plant, found)
    report["values"] = {
        axis: {
            key: {
                "found": float(getattr(getattr(found, axis).motor, key)),
                "true_effective": truth[axis][key],
                "error_pct": round(100.0 * error, 2),
            }
            for key, error in errors[axis].items()
        }
        for axis in errors
    }
    pid = pid_moves(found, plant)
    report["pid_counts"] = {
        f"{x:+.4g},{y:+.4g} in": [round(m.theta_counts, 2), round(m.xoa_counts, 2)]
        for (x, y), m in pid.items()
    }
    report["pid_worst_counts"] = round(max(m.worst_counts for m in pid.values()), 2)
    feedforward = feedforward_moves(rig, found, plant)
    # worst error per unit of each move, and how far apart the two landed (percent)
    report["feedforward_pu_pct"] = {
        f"{x:+.4g},{y:+.4g} in": {
            "true_table": round(100.0 * f.true_pu, 2),
            "written_rig": round(100.0 * f.found_pu, 2),
            "apart": round(100.0 * f.difference, 2),
        }
        for (x, y), f in feedforward.items()
    }
    return report


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--plant", action="append", help="a plant overlay (name or TOML path)")
    args = parser.parse_args()
    report: dict[str, Any] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for i, plant in enumerate(args.plant or PLANTS):
            directory = Path(tmp) / str(i)
            directory.mkdir()
            report[Path(plant).stem] = figures(plant, directory)
            print(json.dumps({Path(plant).stem: report[Path(plant).stem]}, indent=2), flush=True)


if __name__ == "__main__":
    main()
