"""A first estimate of what the experiment shows, by linear regression on its readings.

The output-error fit (`fit`) polishes the plant model's values against the pots, but from
a start three times off (a motor swapped for one with a third of the gearing) its stick
events send it astray. Seen from the motor volts u (the D/A's times the amplifier's gain),
each joint q obeys, while it slides,

    u = k_a q'' + k_v q' + u_c sign(q')

k_a the volts per joint acceleration, k_v the volts per joint speed (back-EMF and viscous
friction: the damping), u_c the Coulomb friction in volts; these three and the break-away
volts are all that voltage and position can tell (every torque is seen divided by the
torque per volt). Differencing the pot at the half ticks (the D/A holds u over a tick)
gives q' and q''; least squares over the sliding ticks gives the three, and the
stretches' ramps (`identify.stretches` in meta.json) the break-away. `motor_values` turns
them into the rig's motor keys with R, Kt, Kb and D held at the config's: an effective
gearing for k_v, J for k_a, Tc and Ts for the friction volts.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from prctl.config import RigConfig
from prctl.identify.excitation import Axis
from prctl.identify.fit import Window
from prctl.plant.dynamics import Drives

#: sliding: faster than this many pot counts a tick (the local quadratic's speed; its
#: noise is a twentieth of a count a tick at 1 mV)
SLIDING_COUNTS = 0.3
#: ticks of the local quadratic the speed and acceleration are taken from (odd)
SMOOTH_TICKS = 9


@dataclass(frozen=True)
class Observed:
    """What voltage and position show of one joint (motor volts; joint units, SI)."""

    k_a: float  # V per joint unit/s²
    k_v: float  # V per joint unit/s
    u_c: float  # V
    u_s: float  # V, the break-away


def observe(rig: RigConfig, windows: Sequence[Window], breakaway_dac: float) -> Observed:
    """The regression over the windows' sliding ticks; `breakaway_dac` the ramps' (D/A V).

    The joint's speed and acceleration at each tick are a local quadratic's over
    `SMOOTH_TICKS` (Savitzky-Golay): differences of single readings are noisy enough to
    pull least squares' slopes toward 0 (errors in the regressors), which costs k_v tens
    of percent on a slow joint. They are set against the mean of the volts the D/A held
    before and after the tick. The quadratic blurs transients shorter than its span, so
    k_a comes out low (by half on Table C.5's motor): a start the fit corrects, where
    k_v and u_c come out within a few percent.
    """
    from scipy.signal import savgol_filter

    axis = windows[0].axis
    section = getattr(rig, axis)
    period = rig.control.period
    low, high = rig.daq.ai_range
    fast = SLIDING_COUNTS * abs(section.sensor_gain) * (high - low) / 2**rig.daq.ai_bits / period
    rows, volts = [], []
    for window in windows:
        read = np.isfinite(window.pot)
        if window.pot.size <= SMOOTH_TICKS or not read.all():
            continue
        q = window.pot * section.sensor_gain + section.sensor_offset
        dac = window.dac_theta if axis == "theta" else window.dac_xoa
        u = dac[: q.size] * rig.daq.amp_gain
        v = savgol_filter(q, SMOOTH_TICKS, 2, deriv=1, delta=period)[1:]
        a = savgol_filter(q, SMOOTH_TICKS, 2, deriv=2, delta=period)[1:]
        u_mid = 0.5 * (u[1:] + u[:-1])
        edge = SMOOTH_TICKS // 2
        sliding = np.abs(v) > fast
        sliding[:edge] = sliding[-edge:] = False
        # sliding the same way over the whole span the quadratic saw
        same = np.convolve(np.sign(v), np.ones(SMOOTH_TICKS), mode="same")
        sliding &= np.abs(same) == SMOOTH_TICKS
        rows.append(np.column_stack([a, v, np.sign(v)])[sliding])
        volts.append(u_mid[sliding])
    (k_a, k_v, u_c), *_ = np.linalg.lstsq(np.concatenate(rows), np.concatenate(volts))
    u_s = breakaway_dac * rig.daq.amp_gain
    return Observed(
        k_a=float(max(k_a, 0.0)), k_v=float(k_v), u_c=float(min(max(u_c, 0.0), u_s)), u_s=float(u_s)
    )


def motor_values(rig: RigConfig, axis: Axis, seen: Observed) -> dict[str, float]:
    """The axis's J, Tc, Ts and gear ratio that make the config's model show `seen`, with
    its R, Kt, Kb and D held: k_v = g (Kb + D R/Kt), k_a = (J g² + I) R/(g Kt),
    u_c = Tc R/Kt, u_s = Ts R/Kt (g the gearing: N, or N/r for the translation)."""
    motor = getattr(rig, axis).motor
    per_gearing = motor.Kb + motor.D * motor.R / motor.Kt
    gearing = max(seen.k_v, 1e-12) / per_gearing
    drives = Drives.of(rig)
    drive = drives.theta if axis == "theta" else drives.xoa
    link = drive.inertia - motor.J * drive.gearing**2
    inertia = seen.k_a * gearing * motor.Kt / motor.R
    # a J below a tenth of the config's says the regression's k_a is unsure: the fit decides
    j = max((inertia - link) / gearing**2, 0.1 * motor.J)
    ratio = gearing if axis == "theta" else gearing * (motor.radius or 1.0)
    return {
        "J": j,
        "Tc": seen.u_c * motor.Kt / motor.R,
        "Ts": seen.u_s * motor.Kt / motor.R,
        "gear_ratio": ratio,
    }


def starting_values(
    rig: RigConfig, plan: Mapping[Axis, Sequence[Window]], breakaways: Mapping[Axis, float | None]
) -> dict[Axis, dict[str, float]]:
    """Per axis whose ramps saw its break-away, the fit's start (`motor_values`)."""
    return {
        axis: motor_values(rig, axis, observe(rig, windows, breakaway))
        for axis, windows in plan.items()
        if (breakaway := breakaways.get(axis)) is not None
    }


def model_observed(rig: RigConfig, axis: Axis) -> Observed:
    """What the rig's own model shows of the axis: the values `observe` would find."""
    motor = getattr(rig, axis).motor
    drives = Drives.of(rig)
    drive = drives.theta if axis == "theta" else drives.xoa
    g, per_volt = drive.gearing, motor.R / motor.Kt
    return Observed(
        k_a=drive.inertia * per_volt / g,
        k_v=g * (motor.Kb + motor.D * per_volt),
        u_c=motor.Tc * per_volt,
        u_s=motor.Ts * per_volt,
    )
