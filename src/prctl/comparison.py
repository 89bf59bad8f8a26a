"""Measured joints against simulated ones: how far the rig is from its model.

Pure: both paths come in as arrays; the simulated path is resampled onto the measured
ticks' times so a one-tick difference in how the two count their samples cannot pass
for a model error.

Where a joint stopped and whether it overshot are two figures, not one: the *final error*
is how far from the planned goal it ended (signed, + past the goal, − short of it); the
*overshoot* is how far past the goal the path went beyond where it then ended, so a path
that runs past the goal and stays there has a final error and no overshoot, and one that
swings past and comes back to the goal has an overshoot and no final error. Both are per
unit of the planned stroke; an overshoot under `OVERSHOOT_MIN_PU` is none (rounding, or
the mean of the last samples a record's final is against its path's largest reading).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

#: the least overshoot counted as one, per unit of the stroke (0.1 %)
OVERSHOOT_MIN_PU = 1e-3


@dataclass(frozen=True)
class JointComparison:
    """One joint, in SI; final errors and overshoots per unit of the planned stroke."""

    rms_difference: float
    max_abs_difference: float
    planned_final: float
    measured_final: float
    simulated_final: float
    measured_final_error_pu: float | None
    simulated_final_error_pu: float | None
    measured_overshoot_pu: float | None
    simulated_overshoot_pu: float | None

    def as_dict(self, unit: str) -> dict[str, float | None]:
        """The fields, lengths and angles suffixed with their SI `unit` (meta.json style)."""
        return {
            name if name.endswith("_pu") else f"{name}_{unit}": value
            for name, value in asdict(self).items()
        }


def per_unit(value: float, unit: float) -> float | None:
    """value / unit, None where the unit is zero (a joint that was not to move)."""
    return None if unit == 0.0 else value / unit


def final_error_pu(final: float, planned_start: float, planned_final: float) -> float | None:
    """How far from the planned goal a joint stopped, per unit of its stroke (+ past it)."""
    return per_unit(final - planned_final, planned_final - planned_start)


def overshoot_pu(
    path: FloatArray, final: float, planned_start: float, planned_final: float
) -> float | None:
    """How far past the goal `path` went beyond where it ended (`final`), per unit of the
    stroke: 0 for a path that never passed the goal or stayed where it ran to; None for
    a joint that was not to move or a path with no readings."""
    stroke = planned_final - planned_start
    if path.size == 0:
        return None
    progress = per_unit(float(np.max((path - planned_start) * np.sign(stroke))), abs(stroke))
    ended = final_error_pu(final, planned_start, planned_final)
    if progress is None or ended is None:
        return None
    overshoot = progress - 1.0 - max(ended, 0.0)
    return overshoot if overshoot >= OVERSHOOT_MIN_PU else 0.0


def compare_joint(
    t_measured: FloatArray,
    measured: FloatArray,
    t_simulated: FloatArray,
    simulated: FloatArray,
    *,
    planned: FloatArray,
    measured_final: float,
) -> JointComparison:
    """Differences over the measured ticks; finals from the record and the simulation's end.

    Ticks whose reading failed (NaN in the record) are left out of the differences.
    """
    read = np.isfinite(measured) & np.isfinite(t_measured)
    resampled = np.interp(t_measured[read], t_simulated, simulated)
    difference = measured[read] - resampled
    simulated_final = float(simulated[-1])
    start, goal = float(planned[0]), float(planned[-1])
    return JointComparison(
        rms_difference=float(np.sqrt(np.mean(difference**2))) if difference.size else 0.0,
        max_abs_difference=float(np.max(np.abs(difference))) if difference.size else 0.0,
        planned_final=goal,
        measured_final=measured_final,
        simulated_final=simulated_final,
        measured_final_error_pu=final_error_pu(measured_final, start, goal),
        simulated_final_error_pu=final_error_pu(simulated_final, start, goal),
        measured_overshoot_pu=overshoot_pu(measured[read], measured_final, start, goal),
        simulated_overshoot_pu=overshoot_pu(simulated, simulated_final, start, goal),
    )


@dataclass(frozen=True)
class Comparison:
    theta: JointComparison
    xoa: JointComparison
    measured_error_pu: dict[str, float | None]
    simulated_error_pu: dict[str, float | None]

    def as_dict(self) -> dict[str, Any]:
        return {
            "joints": {"theta": self.theta.as_dict("rad"), "xoa": self.xoa.as_dict("m")},
            "error_pu": {"measured": self.measured_error_pu, "simulated": self.simulated_error_pu},
        }
