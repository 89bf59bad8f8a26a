"""Output-error least squares of the plant model to the measured potentiometers, per axis.

The model is `prctl.plant` itself (the code the simulated board runs), played with the
record's D/A volts from the record's pose; the residual is simulated minus measured pot
volts in A/D counts. What voltage and position alone can tell, with none of R, Kt, Kb and
the gearing N known (a motor nobody measured): each joint, seen from its motor volts, obeys
u = k_a q'' + k_v q' + friction volts (`estimate`), so

- the torque per volt N Kt/R is never seen by itself: every torque is seen divided by it.
  R, Kt, Kb, D and L are held at the config's values and the rest is fitted as *effective*
  values that make the config's model show what the rig shows: the gear ratio for the
  damping k_v = N (Kb + D R/Kt) (volts per joint speed), J for the inertia in volts
  k_a = (J N² + I) R/(N Kt), Tc and Ts for the friction in volts Tc R/Kt and Ts R/Kt;
  the table and the PID gains computed from the rig use exactly these combinations;
- J, Tc, Ts and N are each seen in the experiment: N in the steady speeds, J in the step
  transients, Tc in the steady speeds and the stops, Ts in the tick the shaft lets go on a
  slow ramp (to the ramp's 0.5 % per tick);
- the Stribeck velocity is held: the experiment's shafts pass through speeds below a few
  w_s only in the milliseconds after break-away and before sticking, which move the pot
  by less than a count;
- from an ordinary move only Tc is fitted: the move's break-away pulse only bounds Ts
  from above, its slow speeds leave the damping below the noise, and its gentle
  accelerations leave J·alpha far below the friction (a fit of J to a move wanders by
  tens of percent at no cost in the residual).

The fit starts from the regression's estimate (`estimate`) where one is given, else the
config's values. Ts's effect is a staircase (the shaft lets go at a tick), so the
Jacobian's difference step for it spans a few ramp ticks. scipy is imported here, when a
fit runs, so that the command line's start stays light.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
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
UNITS = {"J": "kg*m**2", "Tc": "N*m", "Ts": "N*m", "gear_ratio": "", "stribeck_velocity": "rad/s"}
EXPERIMENT_KEYS = ("J", "Tc", "Ts", "gear_ratio", "stribeck_velocity")
MOVE_KEYS = ("Tc",)
#: the fitted keys that stand for combinations with the held R, Kt, Kb and D (`HELD`)
EFFECTIVE_KEYS = EXPERIMENT_KEYS
#: relative difference steps for the Jacobian, first stage: Ts's spans four ticks of the
#: slow ramp; then, Ts held, the fine ones
COARSE_STEP = {"J": 0.05, "Tc": 0.02, "Ts": 0.02, "gear_ratio": 0.02, "stribeck_velocity": 0.05}
FINE_STEP = {"J": 0.01, "Tc": 0.002, "gear_ratio": 0.002, "stribeck_velocity": 0.02}
#: the fine stage's evaluations (besides its Jacobians'): the stick events make its last
#: steps crawl long after the values stopped changing in their third digit
FINE_ITERATIONS = 10
#: the grids `fit_axis` first places Ts (ramp ticks below the level the ramp stopped at)
#: and then J on (the regression's J is low by up to half, `estimate`)
TS_FACTORS = tuple(0.995**n for n in range(36))
J_FACTORS = tuple(2.0 ** (n / 3) for n in range(-1, 7))
#: and the Stribeck velocity: held at the shaft, it sits at another joint speed when the
#: effective gear ratio is not the gearbox's (by the held Kb's error, tens of percent)
WS_STARTS = (0.6, 1.0, 1.6)
#: evaluations (besides Jacobians) of the smooth ones from each: enough to tell the best
START_ITERATIONS = 4
#: how much less (a share of the squared residual) another Stribeck velocity must leave
#: than the config's to be taken
WS_MARGIN = 0.02
#: the second rounds, about where the first put them
TS_AGAIN = tuple(0.995**n for n in range(-4, 5))
FINER = tuple(2.0 ** (n / 12) for n in range(-2, 3))
#: no value is allowed below this share of the config's
LOWER = {"J": 0.01, "Tc": 0.01, "Ts": 0.01, "gear_ratio": 0.01, "stribeck_velocity": 0.01}
HELD = {
    "R, Kt, Kb, D, L": "held: voltage and position see them only through the torque per "
    "volt N*Kt/R, the damping N*(Kb + D*R/Kt) and the friction volts Tc*R/Kt, Ts*R/Kt; "
    "J, Tc, Ts, gear_ratio and stribeck_velocity are fitted as effective values for those",
}
MOVE_HELD = {
    "J": "held: a move's accelerations leave J*alpha far below the friction",
    "Ts": "held: a move's break-away pulse only bounds it from above",
    "gear_ratio": "held: a move's speeds leave the damping below the noise",
    "stribeck_velocity": "held: a move passes speeds below a few w_s only for milliseconds",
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


def _scan(
    rig: RigConfig,
    axis: Axis,
    windows: Sequence[Window],
    values: Mapping[str, float],
    key: str,
    factors: Sequence[float],
    margin: float = 0.0,
) -> tuple[float, int]:
    """The value of `key` among `factors` times its value in `values` whose residual over
    `windows` is least (the others as in `values`), and the simulations it took; the
    value as it was unless another is better by more than `margin` (a share)."""
    best, least, kept = values[key], math.inf, math.inf
    for factor in factors:
        trial = dict(values) | {key: values[key] * factor}
        trial["Ts"] = max(trial["Ts"], trial["Tc"])
        cost = float(np.sum(residual_counts(with_motor(rig, axis, trial), windows) ** 2))
        if factor == 1.0:
            kept = cost
        if cost < least:
            best, least = trial[key], cost
    return (values[key] if kept <= least * (1.0 + margin) else best), len(factors)


def fit_axis(
    rig: RigConfig,
    axis: Axis,
    windows: Sequence[Window],
    keys: Sequence[str],
    start: Mapping[str, float] | None = None,
    ramps: Sequence[Window] = (),
) -> AxisFit:
    """Fit `keys` of the axis's motor to its windows, starting from `start` (else the
    config's values); `ramps`, an experiment's ramps up to break-away, place Ts first.

    From an experiment (a start and ramps given): Ts on the ramps alone and J on grids,
    then the smooth ones (J, Tc, the gear ratio) by least squares from a few Stribeck
    velocities, the best kept, then the Stribeck velocity and Ts on fine grids. Without
    them (an older record), first all the keys with difference steps wide enough to see
    through Ts's staircase and the stick events' small jumps. Then, Ts held, the smooth
    rest with fine steps and tight tolerances: a table at low speed shows a few tenths of
    a percent in Tc (its break-away pulse, a tenth of a percent in Ts).
    """
    motor = getattr(rig, axis).motor
    config = {key: float(getattr(motor, key)) for key in UNITS}
    values, errors, calls = config | dict(start or {}), {}, 0
    # Ts below Tc is no motor (the config refuses it)
    values["Ts"] = max(values["Ts"], values["Tc"])
    if "Ts" in keys and start is not None and ramps:
        # The residual is rough in Ts (each tick later the shaft lets go shifts all that
        # follows) and an inertia off by half finds a false minimum with Ts off by a few
        # percent: so first Ts on the ramps alone, at most the level that showed the
        # joint moving, then J on a grid.
        for key, factors, where in (("Ts", TS_FACTORS, ramps), ("J", J_FACTORS, windows)):
            values[key], used = _scan(rig, axis, where, values, key, factors)
            calls += used
        # A Tc a few percent off drags a scan of the Stribeck velocity away, and the
        # Stribeck velocity drags Tc: so the smooth ones from a few of it, Ts placed anew
        # for each, and the best kept.
        smooth = {key: COARSE_STEP[key] for key in keys if key not in ("Ts", "stribeck_velocity")}
        best: tuple[float, dict[str, float]] | None = None
        for factor in WS_STARTS if "stribeck_velocity" in keys else (1.0,):
            trial = values | {"stribeck_velocity": values["stribeck_velocity"] * factor}
            trial["Ts"], used = _scan(rig, axis, ramps, trial, "Ts", TS_AGAIN)
            pinned = {key: trial[key] for key in ("Ts", "stribeck_velocity")}
            stage = _solve(
                with_motor(rig, axis, pinned), axis, windows, trial, smooth, 1e-3, START_ITERATIONS
            )
            calls += used + stage.calls
            # the config's Stribeck velocity unless another shows clearly better
            cost = float(stage.fun @ stage.fun) * (1.0 if factor == 1.0 else 1.0 + WS_MARGIN)
            if best is None or cost < best[0]:
                best = (cost, trial | stage.values)
        assert best is not None
        values = best[1]
        for key, factors, where, margin in (
            ("stribeck_velocity", FINER, windows, WS_MARGIN),
            ("Ts", TS_AGAIN, ramps, 0.0),
        ):
            if key in keys:
                values[key], used = _scan(rig, axis, where, values, key, factors, margin)
                calls += used
        if "stribeck_velocity" in keys:
            # held in the last stage: where the pots barely show it (a high gearing puts
            # it at joint speeds no experiment lingers at) least squares lets it wander to
            # its bound, and a move's slow start shows that
            errors["stribeck_velocity"] = values["stribeck_velocity"] * (FINER[3] - 1.0) / 2.0
        values["Ts"] = max(values["Ts"], values["Tc"])
        # the grid's half step: the shaft lets go at a ramp tick
        errors["Ts"] = values["Ts"] * (1.0 - TS_FACTORS[1]) / 2.0
    elif "Ts" in keys:
        steps = {key: COARSE_STEP[key] for key in keys}
        coarse = _solve(rig, axis, windows, values, steps, 1e-3)
        values, errors, calls = values | coarse.values, coarse.errors, calls + coarse.calls
    fixed = with_motor(
        rig,
        axis,
        {"Ts": max(values["Ts"], values["Tc"]), "stribeck_velocity": values["stribeck_velocity"]},
    )
    steps = {key: FINE_STEP[key] for key in keys if key not in ("Ts", "stribeck_velocity")}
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
    rig: RigConfig,
    plan: Mapping[Axis, Sequence[Window]],
    keys: Sequence[str],
    starts: Mapping[Axis, Mapping[str, float]] | None = None,
    ramps: Mapping[Axis, Sequence[Window]] | None = None,
) -> list[AxisFit]:
    """`fit_axis` for each axis of `plan`, in order, from `starts` (per axis; else the
    config's values); two axes are fitted side by side in two processes (the axes are
    independent, and the machine has two cores)."""
    axes = list(plan)
    begin = [(starts or {}).get(a) for a in axes]
    up = [(ramps or {}).get(a, ()) for a in axes]
    if len(axes) == 1:
        return [fit_axis(rig, axes[0], plan[axes[0]], keys, begin[0], up[0])]
    with ProcessPoolExecutor(max_workers=len(axes)) as pool:
        windows = [plan[a] for a in axes]
        return list(pool.map(fit_axis, repeat(rig), axes, windows, repeat(keys), begin, up))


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
