"""Output-error least squares of the plant model to the measured potentiometers, per axis.

The model is `prctl.plant` itself (the code the simulated board runs), played with the
record's D/A volts from the record's pose; the residual is simulated minus measured pot
volts in A/D counts. What voltage and position alone can tell, with R, Kt, L and the
gearing given (the fit sees torques only through Kt/R, so an error in Kt scales every
identified torque alike):

- the torque balance is Kt (V - Kb w)/R = J' dw/dt + friction + D w, so Kb and D act as
  one damping Kt Kb/R + D: Kb is held at the config's value and D is fitted (D then
  absorbs any error in Kb, and is often the smaller part of the damping);
- J, Tc and Ts are each seen in the experiment: J in the step transients, Tc in the
  steady speeds and the stops, Ts in the tick the shaft lets go on the slow ramp (to the
  ramp's 0.5 % per tick);
- the Stribeck velocity is held: the experiment's shafts pass through speeds below a few
  w_s only in the milliseconds after break-away and before sticking, which move the pot
  by less than a count;
- from an ordinary move only Tc is fitted: the move's break-away pulse only bounds Ts
  from above, its slow speeds leave D below the noise, and its gentle accelerations
  leave J·alpha far below the friction (a fit of J to a move wanders by tens of percent
  at no cost in the residual).

Ts's effect is a staircase (the shaft lets go at a tick), so the Jacobian's difference
step for it spans a few ramp ticks. scipy is imported here, when a fit runs, so that the
command line's start stays light.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field, replace
from itertools import repeat

import numpy as np
from numpy.typing import NDArray

from prctl.config import RigConfig
from prctl.identify.excitation import Axis
from prctl.plan.planner import Pose
from prctl.plant.playback import simulate_dac
from prctl.runner.sensors import ai_lsb

FloatArray = NDArray[np.float64]

#: every motor key a fit may free, with its SI unit (for the rig file and the table)
UNITS = {"J": "kg*m**2", "Tc": "N*m", "Ts": "N*m", "D": "N*m*s/rad"}
EXPERIMENT_KEYS = ("J", "Tc", "Ts", "D")
MOVE_KEYS = ("Tc",)
#: relative difference steps for the Jacobian, first stage: Ts's spans four ticks of the
#: slow ramp; then, Ts held, the fine ones
COARSE_STEP = {"J": 0.05, "Tc": 0.02, "Ts": 0.02, "D": 0.05}
FINE_STEP = {"J": 0.01, "Tc": 0.002, "D": 0.01}
#: the fine stage's evaluations (besides its Jacobians'): the stick events make its last
#: steps crawl long after the values stopped changing in their third digit
FINE_ITERATIONS = 10
#: no value is allowed below this share of the config's (D may reach 0)
LOWER = {"J": 0.05, "Tc": 0.05, "Ts": 0.05, "D": 0.0}
HELD = {
    "R, Kt, L, gear_ratio": "given: every identified torque is in the config's Kt/R (a Kt "
    "that is 1 % off scales J, Tc, Ts and D by 1 % alike)",
    "Kb": "held: with R and Kt given, Kb and D act as one damping Kt*Kb/R + D; D is fitted",
    "stribeck_velocity": "held: the shaft passes speeds below a few w_s only for "
    "milliseconds at break-away and stops",
}
MOVE_HELD = {
    "J": "held: a move's accelerations leave J*alpha far below the friction",
    "Ts": "held: a move's break-away pulse only bounds it from above",
    "D": "held: a move's speeds leave it below the noise",
}


@dataclass(frozen=True)
class Window:
    """Ticks of a record fitted for one axis: the D/A volts played and its pot's readings.

    `start` is the pose at the first tick; `pot` the axis's pot volts read at each tick
    (NaN where a read failed, left out of the fit).
    """

    axis: Axis
    start: Pose
    dac_theta: FloatArray
    dac_xoa: FloatArray
    pot: FloatArray
    source: str


@dataclass(frozen=True)
class AxisFit:
    """One axis's identified motor values (SI), with their standard errors."""

    axis: Axis
    config: dict[str, float]
    values: dict[str, float]
    errors: dict[str, float]
    held: dict[str, str]
    #: RMS of simulated minus measured pot, A/D counts: with the config's and these values
    rms_counts_config: float
    rms_counts: float
    simulations: int
    windows: tuple[Window, ...] = field(repr=False)


def with_motor(rig: RigConfig, axis: Axis, values: dict[str, float]) -> RigConfig:
    """The rig with `values` in place of its axis's motor keys (not re-validated: fast)."""
    section = getattr(rig, axis)
    motor = section.motor.model_copy(update=values)
    return rig.model_copy(update={axis: section.model_copy(update={"motor": motor})})


def simulated_pot(rig: RigConfig, window: Window) -> FloatArray:
    """The window's pot volts as the model of `rig` predicts them (not quantised)."""
    run = simulate_dac(rig, window.start, window.dac_theta, window.dac_xoa)
    section = getattr(rig, window.axis)
    joint = (run.theta if window.axis == "theta" else run.xoa)[: window.pot.size]
    return np.asarray((joint - section.sensor_offset) / section.sensor_gain, dtype=np.float64)


def residual_counts(rig: RigConfig, windows: Sequence[Window]) -> FloatArray:
    """Simulated minus measured pot volts over all windows, in A/D counts (read ticks)."""
    lsb = ai_lsb(rig)
    parts = []
    for window in windows:
        read = np.isfinite(window.pot)
        parts.append((simulated_pot(rig, window)[read] - window.pot[read]) / lsb)
    return np.concatenate(parts) if parts else np.zeros(0)


def rms(values: FloatArray) -> float:
    return float(np.sqrt(np.mean(values**2))) if values.size else 0.0


@dataclass(frozen=True)
class _Stage:
    values: dict[str, float]
    errors: dict[str, float]
    fun: FloatArray
    calls: int


def _solve(
    rig: RigConfig,
    axis: Axis,
    windows: Sequence[Window],
    start: dict[str, float],
    steps: dict[str, float],
    tolerance: float,
    iterations: int | None = None,
) -> _Stage:
    """Least squares over the keys of `steps` (their Jacobian difference steps), from
    `start`; the axis's other motor values as in `rig`."""
    from scipy.optimize import least_squares

    keys = list(steps)
    # the free values in units of the starting ones, so that the fit sees numbers near 1
    scale = np.array([start[key] for key in keys])
    calls = [0]

    def residuals(x: FloatArray) -> FloatArray:
        calls[0] += 1
        values = dict(zip(keys, (x * scale).tolist(), strict=True))
        return residual_counts(with_motor(rig, axis, values), windows)

    config = getattr(rig, axis).motor
    lower = np.array([LOWER[key] * getattr(config, key) for key in keys]) / scale
    result = least_squares(
        residuals,
        np.ones(len(keys)),
        bounds=(lower, np.inf),
        diff_step=np.array([steps[key] for key in keys]),
        x_scale="jac",
        xtol=tolerance,
        ftol=tolerance**2,
        max_nfev=iterations,
    )
    errors = _standard_errors(result.jac, result.fun, len(keys)) * scale
    return _Stage(
        values=dict(zip(keys, (result.x * scale).tolist(), strict=True)),
        errors=dict(zip(keys, errors.tolist(), strict=True)),
        fun=result.fun,
        calls=calls[0],
    )


def _head(window: Window) -> Window:
    """The window's first half: an experiment's + and - segments, back where it started."""
    n = max(window.pot.size // 2, 1)
    return replace(
        window, dac_theta=window.dac_theta[:n], dac_xoa=window.dac_xoa[:n], pot=window.pot[:n]
    )


def fit_axis(rig: RigConfig, axis: Axis, windows: Sequence[Window], keys: Sequence[str]) -> AxisFit:
    """Fit `keys` of the axis's motor to its windows, starting from the config's values.

    With Ts among the keys, first all of them on the first half of each window, with
    difference steps wide enough to see through Ts's staircase and the stick events'
    small jumps. Then, Ts held (where the first stage put it, else the config's), the
    smooth rest on the whole windows with fine steps and tight tolerances: the first
    stage leaves Tc and D traded against each other by a few tenths of a percent, and a
    table at low speed shows that much.
    """
    motor = getattr(rig, axis).motor
    config = {key: float(getattr(motor, key)) for key in UNITS}
    values, errors, calls = dict(config), {}, 0
    if "Ts" in keys:
        steps = {key: COARSE_STEP[key] for key in keys}
        coarse = _solve(rig, axis, [_head(w) for w in windows], config, steps, 1e-3)
        values, errors, calls = values | coarse.values, coarse.errors, coarse.calls
    fixed = with_motor(rig, axis, {"Ts": values["Ts"]})
    steps = {key: FINE_STEP[key] for key in keys if key != "Ts"}
    fine = _solve(fixed, axis, windows, values, steps, 1e-6, FINE_ITERATIONS)
    values = {key: (values | fine.values)[key] for key in keys}
    errors = errors | fine.errors
    held = dict(HELD) | ({} if set(keys) >= set(EXPERIMENT_KEYS) else MOVE_HELD)
    return AxisFit(
        axis=axis,
        config=config,
        values=values,
        errors=errors,
        held={key: why for key, why in held.items() if key not in keys},
        rms_counts_config=rms(residual_counts(rig, windows)),
        rms_counts=rms(fine.fun),
        simulations=calls + fine.calls + 1,
        windows=tuple(windows),
    )


def fit_axes(
    rig: RigConfig, plan: Mapping[Axis, Sequence[Window]], keys: Sequence[str]
) -> list[AxisFit]:
    """`fit_axis` for each axis of `plan`, in order; two axes are fitted side by side in
    two processes (the axes are independent, and the machine has two cores)."""
    axes = list(plan)
    if len(axes) == 1:
        return [fit_axis(rig, axes[0], plan[axes[0]], keys)]
    with ProcessPoolExecutor(max_workers=len(axes)) as pool:
        return list(pool.map(fit_axis, repeat(rig), axes, [plan[a] for a in axes], repeat(keys)))


def _standard_errors(jac: FloatArray, fun: FloatArray, free: int) -> FloatArray:
    """sqrt(diag((JᵀJ)⁻¹) s²), s² the residual variance; inf where J says nothing."""
    dof = max(fun.size - free, 1)
    variance = float(fun @ fun) / dof
    try:
        covariance = np.linalg.inv(jac.T @ jac) * variance
    except np.linalg.LinAlgError:
        return np.full(free, math.inf)
    diagonal = np.diag(covariance)
    return np.asarray(
        np.where(diagonal >= 0.0, np.sqrt(np.abs(diagonal)), math.inf), dtype=np.float64
    )
