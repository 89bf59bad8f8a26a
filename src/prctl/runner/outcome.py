"""What a move achieved: the final pose, the picture's error per unit, each axis's progress."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from prctl.config import RigConfig
from prctl.plan.planner import Pose
from prctl.records.schema import Column, CountsMeta, ErrorMeta
from prctl.runner.sensors import ai_lsb

#: settle samples averaged for the final pose (0.1 s at 100 Hz)
FINAL_SAMPLES = 10


@dataclass(frozen=True)
class PictureError:
    """The picture point's error per unit (docs/design.md §7.6); None where the target is 0."""

    x: float | None
    y: float | None

    def as_meta(self) -> ErrorMeta:
        return {"x": self.x, "y": self.y}


def picture_point(rig: RigConfig, pose: Pose) -> tuple[float, float]:
    """The picture point `pose` brings under the camera: (x_c − X, −Y) of the tip (X, Y)."""
    l1 = rig.geometry.l1
    x_tip = pose.xoa + l1 * math.cos(pose.theta)
    y_tip = l1 * math.sin(pose.theta)
    return rig.geometry.x_camera - x_tip, -y_tip


def picture_error(rig: RigConfig, x: float, y: float, final: Pose) -> PictureError:
    """err_x = (x − x_reached)/x, err_y = (y − y_reached)/y: relative to the target."""
    reached_x, reached_y = picture_point(rig, final)
    return PictureError(
        x=None if x == 0 else (x - reached_x) / x,
        y=None if y == 0 else (y - reached_y) / y,
    )


def final_pose(rows: NDArray[np.float64], n: int = FINAL_SAMPLES) -> tuple[Pose, int] | None:
    """The mean joints of the last `n` recorded ticks, and how many were averaged."""
    measured = np.isfinite(rows[:, Column.theta_rad]) & np.isfinite(rows[:, Column.xoa_m])
    last = rows[measured][-n:]
    if last.shape[0] == 0:
        return None
    theta, xoa = last[:, Column.theta_rad].mean(), last[:, Column.xoa_m].mean()
    return Pose(theta=float(theta), xoa=float(xoa)), int(last.shape[0])


def reached(start: float, planned_end: float, final: float, resolution: float) -> float | None:
    """The fraction of the planned joint travel covered; None for a move below `resolution`."""
    planned = planned_end - start
    if abs(planned) < resolution:
        return None
    return (final - start) / planned


def error_counts(rig: RigConfig, planned: Pose, final: Pose) -> CountsMeta:
    """Each joint's final error in A/D counts of its pot: the sensor's own resolution
    (one count of the prototype's rotation pot is about 25 µm at the picture point)."""
    lsb = ai_lsb(rig)
    return {
        "theta": (final.theta - planned.theta) / (abs(rig.theta.sensor_gain) * lsb),
        "xoa": (final.xoa - planned.xoa) / (abs(rig.xoa.sensor_gain) * lsb),
    }
