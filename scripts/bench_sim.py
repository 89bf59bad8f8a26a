"""Benchmark the plant: simulated seconds per wall second for a whole prototype move.

The thesis's set point (x = y = 0.1378 in from home) is planned and its D/A table played
through the plant (`simulate_dac`), then the same ODE (the same right-hand side, with
the voltages held per control period) through `scipy.integrate.solve_ivp(method="RK23",
max_step=0.6 ms)`, in the same run. solve_ivp cannot change which axes are stuck within
a call, so there stiction is decided once per control period instead of once per step;
its final joints are printed beside the plant's. Prints JSON:

    python scripts/bench_sim.py [--repeats N] [--ivp-repeats N]
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray
from scipy.integrate import solve_ivp

from prctl.config import RigConfig, load_rig
from prctl.plan.inverse_model import CommandTable
from prctl.plan.moveplan import home_pose, plan_table
from prctl.plant import simulate_dac
from prctl.plant.dynamics import Drives, Modes, State, make_dynamics
from prctl.plant.electronics import Converter, motor_volts

INCH = 0.0254
MAX_STEP = 0.6e-3


def solve_ivp_playback(rig: RigConfig, table: CommandTable) -> tuple[float, float]:
    """The table through solve_ivp, one call per control period; the final joints."""
    drives = Drives.of(rig)
    dac = Converter(*rig.daq.ao_range, rig.daq.ao_bits)
    start = home_pose(rig)
    state: State = (start.theta, start.xoa, 0.0, 0.0, 0.0, 0.0)
    modes: Modes = (0.0, 0.0)
    period = rig.control.period
    for d_theta, d_xoa in zip(table.theta.dac, table.xoa.dac, strict=True):
        volts = motor_volts(rig, (dac.convert(float(d_theta)), dac.convert(float(d_xoa))))
        rates, release = make_dynamics(drives, volts, (0.0, 0.0))
        modes = release(state, modes)
        d1, d2 = modes

        def fun(_t: float, y: NDArray[np.float64], rates: Callable[..., tuple[float, ...]] = rates,
                d1: float = d1, d2: float = d2) -> list[float]:  # fmt: skip
            dw1, dw2, di1, di2 = rates(y[0], y[2], y[3], y[4], y[5], d1, d2)
            return [y[2] / drives.theta.gearing, y[3] / drives.xoa.gearing, dw1, dw2, di1, di2]

        y = solve_ivp(fun, (0.0, period), state, method="RK23", max_step=MAX_STEP).y[:, -1]
        w1, w2 = (0.0 if d * w <= 0.0 else w for d, w in zip(modes, y[2:4], strict=True))
        modes = (d1 if w1 else 0.0, d2 if w2 else 0.0)
        state = (float(y[0]), float(y[1]), w1, w2, float(y[4]), float(y[5]))
    return state[0], state[1]


def rates_of(simulated_s: float, run: Callable[[], object], repeats: int) -> dict[str, float]:
    """Simulated seconds per wall second over `repeats` runs: the best (the least
    disturbed by other processes, as `timeit` advises) and the median."""
    walls = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        run()
        walls.append(time.perf_counter() - t0)
    return {
        "best_x_realtime": round(simulated_s / min(walls), 1),
        "median_x_realtime": round(simulated_s / statistics.median(walls), 1),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=9)
    parser.add_argument("--ivp-repeats", type=int, default=3)
    args = parser.parse_args()
    rig = load_rig("prototype")
    start = home_pose(rig)
    table = plan_table(rig, start, 0.1378 * INCH, 0.1378 * INCH)
    period = rig.control.period
    ticks = len(table.theta.dac)
    settle_ticks = round(rig.control.settle_time / period)

    def table_only() -> object:
        return simulate_dac(rig, start, table.theta.dac, table.xoa.dac)

    def with_settle() -> object:
        return simulate_dac(rig, start, table.theta.dac, table.xoa.dac, settle_ticks=settle_ticks)

    plant = rates_of(ticks * period, table_only, args.repeats)
    plant_settle = rates_of((ticks + settle_ticks) * period, with_settle, args.repeats)
    ivp = rates_of(ticks * period, lambda: solve_ivp_playback(rig, table), args.ivp_repeats)
    final = simulate_dac(rig, start, table.theta.dac, table.xoa.dac).final
    ivp_theta, ivp_xoa = solve_ivp_playback(rig, table)
    print(
        json.dumps(
            {
                "move": {"rig": "prototype", "x_in": 0.1378, "y_in": 0.1378, "ticks": ticks},
                "plant_table": plant,
                "plant_table_and_settle": {**plant_settle, "settle_s": settle_ticks * period},
                "solve_ivp_rk23_table": ivp,
                "ratio_plant_to_solve_ivp": round(
                    plant["best_x_realtime"] / ivp["best_x_realtime"], 1
                ),
                "final_plant": {"theta_rad": final.theta, "xoa_m": final.xoa},
                "final_solve_ivp": {"theta_rad": ivp_theta, "xoa_m": ivp_xoa},
                "repeats": {"plant": args.repeats, "solve_ivp": args.ivp_repeats},
            },
            indent=2,
        )
    )


if __name__ == "__main__":
    main()
