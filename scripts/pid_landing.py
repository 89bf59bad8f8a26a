"""How close `--mode pid` lands, beside the feedforward alone, as JSON (virtual time).

For each plant (sim:// URL) and target, one move per mode on the simulated board; the
figures are the errors per unit (docs/design.md §7.6) and the worst of them. The gains are the
rig config's unless `--theta-pid` / `--xoa-pid` give others (SI: V/rad, V/(rad*s),
V*s/rad and V/m, V/(m*s), V*s/m), which is how the shipped defaults were chosen:

    python scripts/pid_landing.py --rig prototype --theta-pid 600,3000,10
"""

from __future__ import annotations

import argparse
import copy
import json
import tempfile
from pathlib import Path
from typing import Any

from prctl.boards.registry import open_board
from prctl.clock import VirtualClock
from prctl.config import RigConfig, load_rig, validate_rig
from prctl.records.schema import MODES
from prctl.runner import MoveOptions, Target, run_move

INCH = 0.0254
#: targets (in) inside both axes' reach whose tables the D/A does not clip
TARGETS = {
    "prototype": [(0.1378, 0.1378), (0.2, -0.1), (-0.15, 0.25), (0.05, -0.3)],
    "model": [(1.0, 1.0), (1.5, -1.0), (-1.0, 2.0), (0.5, -2.5)],
}
PLANTS = (
    "sim://?plant={rig}-tables",
    "sim://?plant={rig}-tables&noise=0.002&seed=1",
    "sim://?noise=0.002&seed=3",
)
UNITS = {"theta": ("V/rad", "V/(rad*s)", "V*s/rad"), "xoa": ("V/m", "V/(m*s)", "V*s/m")}


def with_gains(rig: RigConfig, axis: str, gains: str | None) -> RigConfig:
    if gains is None:
        return rig
    raw = copy.deepcopy(rig.raw)
    values = [float(v) for v in gains.split(",")]
    raw[axis]["pid"] = {
        k: f"{v} {u}" for k, v, u in zip(("kp", "ki", "kd"), values, UNITS[axis], strict=True)
    }
    return validate_rig(raw, f"{rig.source} with {axis}.pid = {gains}")


def landing(rig: RigConfig, url: str, x: float, y: float, mode: str, runs: Path) -> dict[str, Any]:
    clock = VirtualClock()
    options = MoveOptions(mode="pid" if mode == "pid" else "feedforward", runs_dir=runs)
    with open_board(url, rig, clock) as board:
        result = run_move(rig, board, clock, Target(x * INCH, y * INCH), options)
    error = result.meta["error_pu"]
    return {"status": result.status, "error_x": error["x"], "error_y": error["y"]}


def worst(rows: list[dict[str, Any]]) -> float:
    return max(
        abs(r[k] or 0.0) if r["status"] == "completed" else float("inf")
        for r in rows
        for k in ("error_x", "error_y")
    )


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--rig", default="prototype", choices=sorted(TARGETS))
    parser.add_argument("--theta-pid", help="KP,KI,KD for theta (SI)")
    parser.add_argument("--xoa-pid", help="KP,KI,KD for xoa (SI)")
    args = parser.parse_args()
    rig = with_gains(with_gains(load_rig(args.rig), "theta", args.theta_pid), "xoa", args.xoa_pid)
    report: dict[str, Any] = {
        "rig": args.rig,
        "gains": {axis: getattr(rig, axis).pid.model_dump() for axis in ("theta", "xoa")},
        "moves": [],
    }
    with tempfile.TemporaryDirectory() as runs:
        for plant in PLANTS:
            url = plant.format(rig=args.rig)
            for x, y in TARGETS[args.rig]:
                for mode in MODES:
                    row = landing(rig, url, x, y, mode, Path(runs))
                    report["moves"].append(
                        {"board": url, "x_in": x, "y_in": y, "mode": mode, **row}
                    )
    for mode in MODES:
        report[f"worst_{mode}"] = worst([m for m in report["moves"] if m["mode"] == mode])
    print(json.dumps(report, indent=2))


if __name__ == "__main__":
    main()
