"""Benchmark the batched plant against the one-move plant, in the same run.

A workspace map plays many tables of the thesis's length (its 3.6 s move and the 1 s
settle: 4.6 s of plant time each). Here `--moves` set points of a grid around the
thesis's (x in [-0.2, 0.3] in, y in [-0.3, 0.3] in, all reachable from home) are planned and their
D/A tables played through `prctl.plant.batch.play_dac` at once, then `--single` of the
same tables one at a time through `simulate_dac`, whose rate gives the time the
one-at-a-time way would take for all of them, then the batch again cut in `--jobs`
pieces played by as many forked processes (as `prctl map --jobs` plays its chunks). The
plant is the printed-table one by default, on which some set points stick at break-away
(the case a map is for). Prints
JSON (wall and CPU seconds: other work on the machine shows as their difference):

    python scripts/bench_map.py [--moves 1000] [--single 20] [--plant prototype-tables] [--jobs N]
"""

from __future__ import annotations

import argparse
import functools
import json
import math
import multiprocessing
import os
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from prctl.config import RigConfig, load_rig, with_plant
from prctl.plan.moveplan import home_pose, plan_table
from prctl.plan.planner import Pose
from prctl.plant import simulate_dac
from prctl.plant.batch import FloatArray, play_dac

INCH = 0.0254
X_IN = (-0.2, 0.3)
Y_IN = (-0.3, 0.3)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--moves", type=int, default=1000)
    parser.add_argument("--single", type=int, default=20, help="moves timed one at a time")
    parser.add_argument("--plant", default="prototype-tables", help="a plants/ overlay, or ''")
    parser.add_argument("--jobs", type=int, default=len(os.sched_getaffinity(0)))
    args = parser.parse_args()
    rig = load_rig("prototype")
    plant = with_plant(rig, args.plant) if args.plant else rig
    start = home_pose(rig)
    side = math.ceil(math.sqrt(args.moves))
    xs = np.linspace(*X_IN, side) * INCH
    ys = np.linspace(*Y_IN, side) * INCH
    points = [(float(x), float(y)) for x in xs for y in ys][: args.moves]
    tables = [plan_table(rig, start, x, y) for x, y in points]
    gain = rig.daq.amp_gain
    dac_theta = np.array([t.theta.u / gain for t in tables])
    dac_xoa = np.array([t.xoa.u / gain for t in tables])
    settle = round(rig.control.settle_time / rig.control.period)
    moves = len(tables)

    wall, cpu = time.perf_counter(), time.process_time()
    batch = play_dac([plant] * moves, [start] * moves, dac_theta, dac_xoa, settle_ticks=settle)
    batch_wall, batch_cpu = time.perf_counter() - wall, time.process_time() - cpu

    # spread over the grid, so that sticking and landing set points are both timed
    chosen = np.linspace(0, moves - 1, min(args.single, moves)).round().astype(int)
    worst = 0.0
    wall, cpu = time.perf_counter(), time.process_time()
    for m in chosen:
        alone = simulate_dac(plant, start, dac_theta[m], dac_xoa[m], settle_ticks=settle)
        worst = max(worst, abs(alone.theta[-1] - batch.theta[m, -1]))
    single_wall, single_cpu = time.perf_counter() - wall, time.process_time() - cpu
    per_move = single_wall / len(chosen)

    pieces = np.array_split(np.arange(moves), args.jobs)
    wall = time.perf_counter()
    with ProcessPoolExecutor(args.jobs, mp_context=multiprocessing.get_context("fork")) as pool:
        parts = list(
            pool.map(
                functools.partial(_play, plant, start, settle),
                [dac_theta[p] for p in pieces],
                [dac_xoa[p] for p in pieces],
            )
        )
    jobs_wall = time.perf_counter() - wall
    assert np.array_equal(np.concatenate(parts), batch.theta[:, -1])
    plant_s = (dac_theta.shape[1] + settle) * rig.control.period
    print(
        json.dumps(
            {
                "moves": moves,
                "plant_time_per_move_s": round(plant_s, 3),
                "plant": args.plant or "prototype",
                "batched_wall_s": round(batch_wall, 3),
                "batched_cpu_s": round(batch_cpu, 3),
                "batched_moves_per_s": round(moves / batch_wall, 1),
                f"batched_on_{args.jobs}_processes_wall_s": round(jobs_wall, 3),
                "single_moves_timed": len(chosen),
                "single_wall_s_per_move": round(per_move, 4),
                "single_cpu_s_per_move": round(single_cpu / len(chosen), 4),
                "single_moves_per_s": round(1.0 / per_move, 1),
                "single_wall_s_for_all_est": round(per_move * moves, 2),
                "speedup": round(per_move * moves / batch_wall, 1),
                "worst_final_theta_diff_rad": worst,
            },
            indent=2,
        )
    )


def _play(
    plant: RigConfig, start: Pose, settle: int, dac_theta: FloatArray, dac_xoa: FloatArray
) -> FloatArray:
    """One process's piece of the batch: its moves' final theta."""
    n = dac_theta.shape[0]
    run = play_dac([plant] * n, [start] * n, dac_theta, dac_xoa, settle_ticks=settle)
    final: FloatArray = run.theta[:, -1]
    return final


if __name__ == "__main__":
    main()
