"""A map's results as rows (one per set point and mode) and its summary lines.

Per set point: how its move ended, where the picture point landed and how far from the
target (per unit as a run's record has it, as a distance, and per joint in A/D counts),
whether it landed within the rig's tolerance and whether an axis stuck on the way. With
perturbed plants: how many of them land, and how far apart their landings are (the
largest distance of one from their mean).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from prctl.config import RigConfig
from prctl.map.sweep import Outcomes, Planned, Sweep
from prctl.records.schema import Mode
from prctl.runner.control import tolerance
from prctl.runner.sensors import ai_lsb

#: the columns of the map's table, in order (SI values; counts of the A/D)
COLUMNS = (
    "point",
    "mode",
    "x_m",
    "y_m",
    "status",
    "landed",
    "stuck",
    "final_theta_rad",
    "final_xoa_m",
    "x_reached_m",
    "y_reached_m",
    "error_x_pu",
    "error_y_pu",
    "error_m",
    "theta_counts",
    "xoa_counts",
    "samples",
    "landed_fraction",
    "spread_m",
    "worst_error_m",
    "reason",
)

Row = dict[str, object]


@dataclass(frozen=True)
class ModeSummary:
    mode: Mode
    reachable: int
    landed: int
    stuck: int
    aborted: int
    #: set points where every perturbed plant lands (None without --perturb)
    robust: int | None

    def line(self, unreachable: int, samples: int) -> str:
        share = 100.0 * self.landed / self.reachable
        text = (
            f"{self.mode}: {self.landed} of {self.reachable} reachable set points land within "
            f"the rig's tolerance ({share:.1f} %); {self.stuck} stuck, {self.aborted} aborted"
        )
        if self.robust is not None:
            text += (
                f"; {self.robust} ({100.0 * self.robust / self.reachable:.1f} %) land on all "
                f"{samples} perturbed plants"
            )
        return f"{text}; {unreachable} unreachable"


def tolerance_counts(rig: RigConfig) -> dict[str, float]:
    lsb = ai_lsb(rig)
    return {
        "theta": tolerance(rig, rig.theta) / (abs(rig.theta.sensor_gain) * lsb),
        "xoa": tolerance(rig, rig.xoa) / (abs(rig.xoa.sensor_gain) * lsb),
    }


def rows(sweep: Sweep, planned: Planned, outcomes: dict[Mode, Outcomes]) -> list[Row]:
    out: list[Row] = []
    samples = len(sweep.plants) - 1
    for mode in sweep.modes:
        o = outcomes[mode]
        r = 0
        for i, point in enumerate(sweep.points):
            row: Row = dict.fromkeys(COLUMNS)
            row.update(point=i, mode=mode, x_m=point.x_m, y_m=point.y_m, samples=samples)
            if planned.tables[i] is None:
                row.update(status="unreachable", reason=planned.reasons[i])
                out.append(row)
                continue
            x_err = point.x_m - float(o.x_reached[r, 0])
            y_err = point.y_m - float(o.y_reached[r, 0])
            row.update(
                status="aborted" if o.aborted[r, 0] else "completed",
                landed=bool(o.landed[r, 0]),
                stuck=bool(o.stuck[r, 0]),
                final_theta_rad=float(o.theta[r, 0]),
                final_xoa_m=float(o.xoa[r, 0]),
                x_reached_m=float(o.x_reached[r, 0]),
                y_reached_m=float(o.y_reached[r, 0]),
                error_x_pu=None if point.x_m == 0 else x_err / point.x_m,
                error_y_pu=None if point.y_m == 0 else y_err / point.y_m,
                error_m=math.hypot(x_err, y_err),
                theta_counts=float(o.theta_counts[r, 0]),
                xoa_counts=float(o.xoa_counts[r, 0]),
                reason="",
            )
            if samples:
                xs, ys = o.x_reached[r, 1:], o.y_reached[r, 1:]
                row.update(
                    landed_fraction=float(np.mean(o.landed[r, 1:])),
                    spread_m=float(np.max(np.hypot(xs - xs.mean(), ys - ys.mean()))),
                    worst_error_m=float(np.max(np.hypot(point.x_m - xs, point.y_m - ys))),
                )
            out.append(row)
            r += 1
    return out


def summaries(sweep: Sweep, outcomes: dict[Mode, Outcomes]) -> list[ModeSummary]:
    out = []
    for mode in sweep.modes:
        o = outcomes[mode]
        robust = None
        if len(sweep.plants) > 1:
            robust = int(np.count_nonzero(o.landed[:, 1:].all(axis=1)))
        out.append(
            ModeSummary(
                mode=mode,
                reachable=int(o.landed.shape[0]),
                landed=int(np.count_nonzero(o.landed[:, 0])),
                stuck=int(np.count_nonzero(o.stuck[:, 0])),
                aborted=int(np.count_nonzero(o.aborted[:, 0])),
                robust=robust,
            )
        )
    return out
