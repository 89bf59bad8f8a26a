"""A synthetic run directory that follows the record contract (docs/design.md §8, §9).

Built from the real planned table (`prctl.plan.moveplan.plan_table`) and made-up measurements
(a lagging, slightly wavy follow of the plan, loop-back with noise, two ticks that
overran), so the reader and the figures are tested without the runner.
"""

from __future__ import annotations

import csv
import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from prctl.config import RigConfig, load_rig
from prctl.plan.moveplan import plan_table
from prctl.plan.planner import Pose
from prctl.records.tablefile import write_table_csv

SETTLE_TICKS = 20
#: ticks still busy when the next was due (overruns) in the synthetic record
OVERRUN_TICKS = (50, 51)
TARGET_M = (0.0035, 0.0035)
START = Pose(theta=0.01, xoa=0.085)
#: per-tick work times the runner records beyond the contract's ten columns
WORK_COLUMNS = ("read_s", "compute_s", "write_s")

MakeRun = Callable[..., Path]


def _columns(rig: RigConfig, start: Pose, x: float, y: float, out: Path) -> dict[str, Any]:
    table = plan_table(rig, start, x, y)
    write_table_csv(out / "table.csv", table)
    tr = table.trajectory
    period = rig.control.period
    n = tr.ticks + SETTLE_TICKS
    k = np.arange(n)
    rng = np.random.default_rng(7)
    held = np.minimum(np.maximum(k - 2, 0), tr.ticks - 1)  # two ticks behind the plan
    theta = tr.theta[held] + 2e-3 * np.sin(k / 15.0)
    xoa = tr.xoa[held] - 1e-4 * np.sin(k / 20.0)
    ao0 = np.concatenate([table.theta.dac, np.zeros(SETTLE_TICKS)])
    ao1 = np.concatenate([table.xoa.dac, np.zeros(SETTLE_TICKS)])
    lateness = rng.exponential(3e-5, n)
    write = np.full(n, 1e-3)
    write[list(OVERRUN_TICKS)] = 1.05 * period  # a stalled D/A write
    return {
        "t_s": k * period + lateness,
        "lateness_s": lateness,
        "ai0_v": np.concatenate([[0.0], ao0[:-1]]) + rng.normal(0, 2e-3, n),
        "ai1_v": (theta - rig.theta.sensor_offset) / rig.theta.sensor_gain,
        "ai2_v": np.concatenate([[0.0], ao1[:-1]]) + rng.normal(0, 2e-3, n),
        "ai3_v": (xoa - rig.xoa.sensor_offset) / rig.xoa.sensor_gain,
        "ao0_v": ao0,
        "ao1_v": ao1,
        "theta_rad": theta,
        "xoa_m": xoa,
        "phase": np.where(k < tr.ticks, "move", "settle"),
        "read_s": np.full(n, 2e-3),
        "compute_s": np.full(n, 1e-4),
        "write_s": write,
    }


def write_samples_csv(path: Path, columns: dict[str, Any]) -> None:
    names = list(columns)
    with path.open("w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(names)
        for row in zip(*(columns[name] for name in names), strict=True):
            writer.writerow([v if isinstance(v, str) else f"{float(v):.10g}" for v in row])


def _meta(
    rig: RigConfig, columns: dict[str, Any], start: Pose, x: float, y: float
) -> dict[str, Any]:
    final_theta = float(columns["theta_rad"][-1])
    final_xoa = float(columns["xoa_m"][-1])
    tip_x = final_xoa + rig.geometry.l1 * np.cos(final_theta)
    tip_y = rig.geometry.l1 * np.sin(final_theta)
    lateness = columns["lateness_s"]
    return {
        "status": "completed",
        "reason": "move completed",
        "rig": rig.name,
        "board": "sim://?seed=7",
        "config": rig.raw,
        "target": {"x_m": x, "y_m": y},
        "start": {"theta_rad": start.theta, "xoa_m": start.xoa},
        "final": {"theta_rad": final_theta, "xoa_m": final_xoa},
        "error_pu": {
            "x": (x - (rig.geometry.x_camera - tip_x)) / x,
            "y": (y + tip_y) / y,
        },
        "timing": {
            "period_s": rig.control.period,
            "ticks": len(lateness),
            "lateness_p50_s": float(np.percentile(lateness, 50)),
            "lateness_p99_s": float(np.percentile(lateness, 99)),
            "lateness_max_s": float(lateness.max()),
            "overruns": len(OVERRUN_TICKS),
        },
        "outputs_zeroed": True,
        "software": {"prctl": "0.1.0"},
        "operator": "bench 3",
    }


def _fail_at(columns: dict[str, Any], meta: dict[str, Any], tick: int) -> None:
    """Cut the record at `tick`, whose D/A write raised (outputs NaN: nothing written)."""
    for name, values in columns.items():
        columns[name] = values[: tick + 1]
    columns["ao0_v"] = columns["ao0_v"].astype(float)
    columns["ao1_v"] = columns["ao1_v"].astype(float)
    columns["ao0_v"][tick] = columns["ao1_v"][tick] = np.nan
    meta.update(
        status="failed",
        reason=f"board fault at tick {tick}: D/A write failed",
        final=None,
        error_pu={"x": None, "y": None},
    )
    meta["timing"]["ticks"] = tick + 1


def synthesise_run(
    out: Path,
    *,
    rig: str = "prototype",
    start: Pose = START,
    target: tuple[float, float] = TARGET_M,
    with_config: bool = True,
    work_columns: bool = True,
    fail_at: int | None = None,
    meta_changes: dict[str, Any] | None = None,
) -> Path:
    """Write meta.json, samples.csv and table.csv of a plausible run into `out`.

    Without `work_columns` samples.csv has only the contract's ten columns and `phase`;
    `fail_at` makes it a run whose D/A write failed at that tick.
    """
    out.mkdir(parents=True, exist_ok=True)
    x, y = target
    config = load_rig(rig)
    columns = _columns(config, start, x, y, out)
    meta = _meta(config, columns, start, x, y)
    if not work_columns:
        for name in WORK_COLUMNS:
            del columns[name]
    if fail_at is not None:
        _fail_at(columns, meta, fail_at)
    if not with_config:
        del meta["config"]
    meta.update(meta_changes or {})
    write_samples_csv(out / "samples.csv", columns)
    (out / "meta.json").write_text(json.dumps(meta, indent=2))
    return out
