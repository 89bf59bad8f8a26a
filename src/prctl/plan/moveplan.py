"""From a rig, a start pose and a picture point to the command table to play."""

from __future__ import annotations

from prctl.config import RigConfig
from prctl.errors import ConfigError
from prctl.plan.inverse_model import CommandTable, compute_table
from prctl.plan.planner import Pose, plan_move


def home_pose(rig: RigConfig) -> Pose:
    return Pose(theta=0.0, xoa=rig.geometry.xoa_home)


def plan_table(
    rig: RigConfig,
    start: Pose,
    x: float,
    y: float,
    *,
    move_time: float | None = None,
    coupled: bool = False,
) -> CommandTable:
    """Plan the move (docs/design.md §3) and compute its table (§4); refuses unreachable moves."""
    period = rig.control.period
    move_time = rig.control.move_time if move_time is None else move_time
    ticks = move_time / period
    if abs(ticks - round(ticks)) > 1e-6 or round(ticks) < 2:
        raise ConfigError(
            f"move time {move_time:g} s is not a whole number (at least 2) of "
            f"{period:g} s control periods",
            key="--move-time",
        )
    trajectory = plan_move(
        rig.geometry,
        start,
        x,
        y,
        move_time=move_time,
        period=period,
        theta_travel=rig.theta.travel,
        xoa_travel=rig.xoa.travel,
        derivatives=rig.control.derivatives,
    )
    return compute_table(rig, trajectory, coupled=coupled)
