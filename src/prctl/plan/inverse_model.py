"""The computed-torque command table (docs/design.md §4): motor volts for every planned sample.

Per axis and sample, at the motor shaft (seed Appendix B with friction, Appendix F):
u = (J R/Kt) alpha + Kb w + (D R/Kt) w + sgn(w) Tc R/Kt + [k < n_st] sgn(w) (Ts - Tc) R/Kt.
Inductance is neglected (tau_e << dt). The D/A is sent u / amp_gain, clipped to its range.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from prctl.config import Motor, RigConfig
from prctl.plan.links import link_loads
from prctl.plan.planner import Trajectory

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class AxisCommand:
    """One axis's motor-shaft rates and commands, sample by sample."""

    w: FloatArray  # motor shaft speed, rad/s
    alpha: FloatArray  # motor shaft acceleration, rad/s^2
    u: FloatArray  # motor volts (the amplifier's output)
    dac: FloatArray  # D/A volts: u / amp_gain, clipped
    clipped: int  # samples whose D/A value was clipped


@dataclass(frozen=True)
class CommandTable:
    trajectory: Trajectory
    theta: AxisCommand
    xoa: AxisCommand

    @property
    def clipped(self) -> int:
        return self.theta.clipped + self.xoa.clipped


def sgn(w: FloatArray) -> FloatArray:
    """The thesis's sign: sgn(0) = 0 (so the first sample, at rest, has no friction term)."""
    return np.sign(w)


def motor_volts(
    motor: Motor,
    w: FloatArray,
    alpha: FloatArray,
    stiction_ticks: int,
    load_torque: FloatArray | None = None,
) -> FloatArray:
    """Inverse motor model: the voltage that makes the shaft follow (w, alpha)."""
    r_kt = motor.R / motor.Kt
    sign = sgn(w)
    pulse = np.zeros_like(w)
    pulse[:stiction_ticks] = 1.0
    u = (
        motor.J * r_kt * alpha
        + motor.Kb * w
        + motor.D * r_kt * w
        + sign * motor.Tc * r_kt
        + pulse * sign * (motor.Ts - motor.Tc) * r_kt
    )
    if load_torque is not None:
        u = u + load_torque * r_kt
    return np.asarray(u, dtype=np.float64)


def _axis(
    rig: RigConfig,
    motor: Motor,
    gearing: float,
    v: FloatArray,
    a: FloatArray,
    load: FloatArray | None,
) -> AxisCommand:
    w = gearing * v
    alpha = gearing * a
    load_motor = None if load is None else load / gearing
    u = motor_volts(motor, w, alpha, rig.control.stiction_ticks, load_motor)
    low, high = rig.daq.ao_range
    raw = u / rig.daq.amp_gain
    dac = np.clip(raw, low, high)
    return AxisCommand(w=w, alpha=alpha, u=u, dac=dac, clipped=int(np.count_nonzero(dac != raw)))


def compute_table(rig: RigConfig, trajectory: Trajectory, *, coupled: bool = False) -> CommandTable:
    """The command table for a planned move.

    Motor-shaft rates: rotation w = N v; translation w = N v / r. With `coupled`, the
    link loads of seed A.32, reflected through the gears, are added to the feedforward.
    """
    tr = trajectory
    radius = rig.xoa.motor.radius
    assert radius is not None  # guaranteed by XoaAxis validation
    n_theta = rig.theta.motor.gear_ratio
    # Translation: motor angle q = N xoa / r, so the load force reflects as F r / N.
    n_xoa = rig.xoa.motor.gear_ratio / radius
    tau = force = None
    if coupled:
        tau, force = link_loads(rig.geometry, tr.theta, tr.theta_v, tr.theta_a, tr.xoa_a)
    return CommandTable(
        trajectory=tr,
        theta=_axis(rig, rig.theta.motor, n_theta, tr.theta_v, tr.theta_a, tau),
        xoa=_axis(rig, rig.xoa.motor, n_xoa, tr.xoa_v, tr.xoa_a, force),
    )
