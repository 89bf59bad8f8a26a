"""The plant's right-hand side: two geared PM DC motors on the PR linkage (docs/design.md §5).

Per motor, at its shaft (seed B.3, B.7, Figure D.4):

    L di/dt = V - R i - Kb w           (or i = (V - Kb w)/R when L is None)
    J dw/dt = Kt i - T_friction - T_load / gearing
    T_friction = d (Tc + (Ts - Tc) exp(-(w/w_s)²)) + D w   while sliding in direction d

The link loads (`prctl.plant.linkage`) depend on both joints' accelerations, so each
evaluation solves the coupled 2x2 system. Written in plain floats with the constants
bound once per held voltage: numpy's per-call cost would dominate at this size.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from prctl.config import Motor, RigConfig
from prctl.plant.linkage import Linkage

#: (theta, w_theta, w_xoa, i_theta, i_xoa, d_theta, d_xoa) -> (dw_theta, dw_xoa,
#: di_theta, di_xoa); d is 0 for a stuck axis, else the direction it slides in.
Rates = Callable[
    [float, float, float, float, float, float, float], tuple[float, float, float, float]
]
#: theta, xoa, w_theta, w_xoa, i_theta, i_xoa (the currents are states only with L)
State = tuple[float, float, float, float, float, float]
#: per axis: 0 while stuck, else the direction it slides in (+1 or -1)
Modes = tuple[float, float]
#: (state, modes) -> modes, stuck axes released where their stiction gives way
Release = Callable[[State, Modes], Modes]


@dataclass(frozen=True, slots=True)
class Drive:
    """A motor and the joint it drives.

    `gearing`: motor radians per joint unit (N for the rotation, N/r for the
    translation); `inertia`: the joint's own inertia (or mass) plus the motor's,
    reflected through the gears (J gearing²).
    """

    motor: Motor
    gearing: float
    inertia: float

    def current(self, volts: float, w: float, i: float) -> float:
        """The winding current: the state `i`, or algebraic when L is not given."""
        motor = self.motor
        return i if motor.L is not None else (volts - motor.Kb * w) / motor.R


@dataclass(frozen=True, slots=True)
class Drives:
    """The rig's two drives and the linkage's coupling C (kg m) between them."""

    theta: Drive
    xoa: Drive
    coupling: float

    @classmethod
    def of(cls, rig: RigConfig) -> Drives:
        radius = rig.xoa.motor.radius
        assert radius is not None  # guaranteed by XoaAxis validation
        links = Linkage.of(rig.geometry)
        mt, mx = rig.theta.motor, rig.xoa.motor
        g_theta, g_xoa = mt.gear_ratio, mx.gear_ratio / radius
        return cls(
            theta=Drive(mt, g_theta, mt.J * g_theta**2 + links.inertia),
            xoa=Drive(mx, g_xoa, mx.J * g_xoa**2 + links.mass),
            coupling=links.coupling,
        )


def make_rates(drives: Drives, volts: tuple[float, float], loads: tuple[float, float]) -> Rates:
    """The right-hand side with the terminal voltages and external loads held.

    Solved at the motor shafts: with J' the joint inertia reflected to the shaft
    (inertia / gearing²) and k = C sin(theta) / (g_theta g_xoa), the coupled rows are
    J'_theta dw_theta - k dw_xoa = T_theta and -k dw_theta + J'_xoa dw_xoa = T_xoa.
    """
    theta, xoa, coupling = drives.theta, drives.xoa, drives.coupling
    mt, mx = theta.motor, xoa.motor
    v1, v2 = volts
    g1, g2 = theta.gearing, xoa.gearing
    j1, j2 = theta.inertia / g1**2, xoa.inertia / g2**2
    R1, Kb1, Kt1, L1, D1 = mt.R, mt.Kb, mt.Kt, mt.L, mt.D
    R2, Kb2, Kt2, L2, D2 = mx.R, mx.Kb, mx.Kt, mx.L, mx.D
    # the external loads at the shafts
    load1, load2 = loads[0] / g1, loads[1] / g2
    # without L, the torque is linear in w: Kt (V - Kb w)/R - D w - load
    drive1, drive2 = Kt1 * v1 / R1 - load1, Kt2 * v2 / R2 - load2
    damp1, damp2 = Kt1 * Kb1 / R1 + D1, Kt2 * Kb2 / R2 + D2
    Tc1, Tc2 = mt.Tc, mx.Tc
    excess1, excess2 = mt.Ts - mt.Tc, mx.Ts - mx.Tc
    inv_ws1, inv_ws2 = 1.0 / mt.stribeck_velocity, 1.0 / mx.stribeck_velocity
    k_sin = coupling / (g1 * g2)
    k_cos = coupling / (g1 * g1 * g2)
    exp, sin, cos = math.exp, math.sin, math.cos

    def rates(
        th: float, w1: float, w2: float, i1: float, i2: float, d1: float, d2: float
    ) -> tuple[float, float, float, float]:
        if L1 is None:
            t1, di1 = drive1 - damp1 * w1, 0.0
        else:
            t1, di1 = Kt1 * i1 - D1 * w1 - load1, (v1 - R1 * i1 - Kb1 * w1) / L1
        if L2 is None:
            t2, di2 = drive2 - damp2 * w2, 0.0
        else:
            t2, di2 = Kt2 * i2 - D2 * w2 - load2, (v2 - R2 * i2 - Kb2 * w2) / L2
        # Coulomb and Stribeck friction (the Stribeck excess is below rounding past
        # |w| > 6.3 w_s: exp(-40) ~ 4e-18)
        if d1:
            r = w1 * inv_ws1
            r *= r
            t1 -= d1 * (Tc1 + excess1 * exp(-r)) if r < 40.0 else d1 * Tc1
        if d2:
            r = w2 * inv_ws2
            r *= r
            t2 -= d2 * (Tc2 + excess2 * exp(-r)) if r < 40.0 else d2 * Tc2
        if d1 and d2:
            k = k_sin * sin(th)
            t2 += k_cos * cos(th) * w1 * w1  # centripetal
            det = j1 * j2 - k * k
            return (t1 * j2 + k * t2) / det, (j1 * t2 + k * t1) / det, di1, di2
        if d1:
            return t1 / j1, 0.0, di1, di2
        if d2:
            return 0.0, t2 / j2, di1, di2  # theta is stuck: no centripetal term
        return 0.0, 0.0, di1, di2

    return rates


def make_dynamics(
    drives: Drives, volts: tuple[float, float], loads: tuple[float, float]
) -> tuple[Rates, Release]:
    """The right-hand side and the break-away rule, with the voltages and loads held."""
    rates = make_rates(drives, volts, loads)
    return rates, _make_release(rates, drives, volts, loads)


def _make_release(
    rates: Rates, drives: Drives, volts: tuple[float, float], loads: tuple[float, float]
) -> Release:
    """Break-away: (state, modes) -> modes.

    A stuck axis slides, in its direction, when the torque its stiction must hold
    exceeds Ts. That torque is the axis's row of the coupled system with its
    acceleration 0 and the moving axis's from `rates`, friction left out: its
    electromagnetic torque less its share of the link and external loads. A release
    changes what the other axis must hold (the coupling), so it is checked once more.
    """
    theta, xoa, coupling = drives.theta, drives.xoa, drives.coupling
    g1, g2 = theta.gearing, xoa.gearing
    ts1, ts2 = theta.motor.Ts, xoa.motor.Ts

    def held(state: State, d1: float, d2: float) -> tuple[float, float]:
        th, _, w1, w2, i1, i2 = state
        dw1, dw2, _, _ = rates(th, w1, w2, i1, i2, d1, d2)
        c_sin = coupling * math.sin(th)
        theta_v = w1 / g1
        centripetal = coupling * math.cos(th) * theta_v * theta_v
        return (
            theta.motor.Kt * theta.current(volts[0], w1, i1) - (loads[0] - c_sin * dw2 / g2) / g1,
            xoa.motor.Kt * xoa.current(volts[1], w2, i2)
            - (loads[1] - centripetal - c_sin * dw1 / g1) / g2,
        )

    def release(state: State, modes: Modes) -> Modes:
        d1, d2 = modes
        for _ in range(2):
            t1, t2 = held(state, d1, d2)
            released = False
            if not d1 and abs(t1) > ts1:
                d1, released = (1.0 if t1 > 0.0 else -1.0), True
            if not d2 and abs(t2) > ts2:
                d2, released = (1.0 if t2 > 0.0 else -1.0), True
            if not released or (d1 and d2):
                break
        return d1, d2

    return release
