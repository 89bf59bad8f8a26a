"""How close `--mode pid` lands, shipped gains beside gains from the plant's model (JSON).

A grid of set points (8 per rig) × plants (the overlays of `prctl.tune.landing.PLANTS`,
each on the sim:// board with `plant=`) × pot noise levels (fixed seeds), in virtual
time. Per plant, gains and noise it prints the worst final error in A/D counts and per
unit, the longest settle, and how many moves stick-slipped to a stop more than 2 counts
off their plan; `--moves` adds every move. "shipped" is the rig config's gains,
"model" those `prctl tune --rig RIG --plant PLANT` proposes:

    python scripts/pid_landing.py [--plant prototype-a] [--noise 0,0.001] [--moves]
"""

from __future__ import annotations

import argparse
import json
from typing import Any

from prctl.config import load_rig
from prctl.tune.landing import PLANTS, TARGETS, Landing, land, model_tuned

NOISE = (0.0, 0.001, 0.002)
SEED = 1


def summary(moves: list[Landing]) -> dict[str, Any]:
    settles = [m.settle_s for m in moves if m.settle_s is not None]
    return {
        "worst_counts": round(max(m.worst_counts for m in moves), 2),
        "worst_pu": round(max(m.worst_pu for m in moves), 5),
        "settle_max_s": max(settles) if settles else None,
        "settle_time_limit": sum(m.settle == "time_limit" for m in moves),
        "stick_slip": sum(m.stuck for m in moves),
        "moves": len(moves),
    }


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--plant", action="append", choices=sorted(PLANTS))
    parser.add_argument("--noise", help="comma-separated pot noise levels, V (default 0,1,2 mV)")
    parser.add_argument("--moves", action="store_true", help="print every move too")
    args = parser.parse_args()
    noises = NOISE if args.noise is None else tuple(float(v) for v in args.noise.split(","))
    report: list[dict[str, Any]] = []
    for plant in args.plant or PLANTS:
        rig_name = PLANTS[plant]
        for gains, rig in (("shipped", load_rig(rig_name)), ("model", model_tuned(plant))):
            for noise in noises:
                url = f"sim://?plant={plant}&noise={noise}&seed={SEED}"
                moves = [land(rig, url, target) for target in TARGETS[rig_name]]
                row: dict[str, Any] = {"plant": plant, "gains": gains, "noise_v": noise}
                row |= summary(moves)
                if args.moves:
                    row["each"] = [
                        {"x_in": t[0], "y_in": t[1], **vars(m)}
                        for t, m in zip(TARGETS[rig_name], moves, strict=True)
                    ]
                report.append(row)
                print(json.dumps(row), flush=True)


if __name__ == "__main__":
    main()
