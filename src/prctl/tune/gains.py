"""PID gains from the motor model, by pole placement, so feedback fits the rig it runs on.

Gains tuned by hand for one motor stick-slip on another (Table C.5's motor on the
prototype ends 10 A/D counts off with the prototype's gains). Each joint, with its
motor's electrical time constant neglected (L/R is under a millisecond, a tenth of the
period), is seen from the motor volts u as

    m q'' = b u − c q' − friction,   b = g Kt/R,   c = g² (Kt Kb/R + D),   m = J g² + I

with g the gearing (motor radians per joint unit: N, or N/r for the translation) and I
the link's own inertia or mass (`prctl.plant.linkage`). With the PID's derivative on the
measurement, u = Kp e + Ki ∫e − Kd q', the closed loop's characteristic polynomial is

    m s³ + (c + b Kd) s² + b Kp s + b Ki

and the gains place its three poles at −ω (critically damped: a landing that does not
overshoot, so the last approach is from one side and friction does not make it hunt):

    Kp = 3 m ω² / b,   Ki = m ω³ / b,   Kd = (3 m ω − c) / b   (0 when the motor's own
                                                                  damping is already more)

ω is set by the sampling: ω T = `OMEGA_T` (0.2, ω = 20 rad/s at 100 Hz). The zero-order
hold delays by T/2, so at the loop's crossover (about 3 ω − c/m) it costs
(3 ω T)/2 ≈ 0.3 rad (17°) of phase, leaving the critically damped design a phase margin
above 45°; a faster ω would spend that margin on the hold and the derivative filter.
The gains are in the rig config's units: motor volts (before the amplifier's ½) per
joint unit, the pot's gain turning the A/D's volts into that unit.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

from prctl.config import Motor, RigConfig, validate_rig
from prctl.identify.rigfile import Replacement
from prctl.plant.dynamics import Drive, Drives

#: the closed loop's pole magnitude times the sampling period
OMEGA_T = 0.2


@dataclass(frozen=True)
class AxisGains:
    """One joint's gains in SI (V per rad or m; per s; times s), and what they came from."""

    kp: float
    ki: float
    kd: float
    #: the placed poles' magnitude, rad/s
    omega: float
    #: the joint's open-loop constants: b (N*m or N per V), c (per joint unit/s), m
    b: float
    c: float
    m: float


@dataclass(frozen=True)
class RigGains:
    theta: AxisGains
    xoa: AxisGains


def _axis(drive: Drive, omega: float) -> AxisGains:
    motor: Motor = drive.motor
    g = drive.gearing
    b = g * motor.Kt / motor.R
    c = g * g * (motor.Kt * motor.Kb / motor.R + motor.D)
    m = drive.inertia
    return AxisGains(
        kp=3.0 * m * omega**2 / b,
        ki=m * omega**3 / b,
        kd=max(0.0, (3.0 * m * omega - c) / b),
        omega=omega,
        b=b,
        c=c,
        m=m,
    )


def model_gains(rig: RigConfig, omega_t: float = OMEGA_T) -> RigGains:
    """Both joints' PID gains from the rig's motors, gearing and links at its period."""
    drives = Drives.of(rig)
    omega = omega_t / rig.control.period
    return RigGains(theta=_axis(drives.theta, omega), xoa=_axis(drives.xoa, omega))


#: each gain's key in the rig config and the SI unit it is written in, per axis
GAIN_UNITS = {
    "theta": {"kp": "V/rad", "ki": "V/(rad*s)", "kd": "V*s/rad"},
    "xoa": {"kp": "V/m", "ki": "V/(m*s)", "kd": "V*s/m"},
}


def gain_values(gains: RigGains) -> dict[str, float]:
    """The gains by dotted config key (`theta.pid.kp`), SI."""
    return {
        f"{axis}.pid.{key}": getattr(getattr(gains, axis), key)
        for axis, units in GAIN_UNITS.items()
        for key in units
    }


def gain_replacements(gains: RigGains, note: str) -> dict[str, Replacement]:
    """The gains as rig-file replacements (`identify.rigfile.write_rig`), each with `note`:
    what `prctl tune --write` writes, and what `prctl identify` adds to the motor values."""
    return {
        dotted: Replacement(value, GAIN_UNITS[axis][key], note)
        for dotted, value in gain_values(gains).items()
        for axis, _, key in [dotted.split(".")]
    }


def with_gains(rig: RigConfig, gains: RigGains) -> RigConfig:
    """The rig with its PID gains replaced by `gains` (in memory; no file is written)."""
    raw = copy.deepcopy(rig.raw)
    for dotted, value in gain_values(gains).items():
        axis, _, key = dotted.split(".")
        raw[axis]["pid"][key] = f"{value!r} {GAIN_UNITS[axis][key]}"
    return validate_rig(raw, f"{rig.source} with gains from its model")
