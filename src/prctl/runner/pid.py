"""A per-axis PID for a potentiometer: filtered derivative, no wind-up, friction compensated.

Seed Appendix D adds `PID(setpoint − measured)` to the feedforward before the
amplifier's ½ and the D/A's clip. Three changes make it hold position to the pot's
resolution on a rig it was not tuned on:

- The derivative acts on the measurement, not the error, through a first-order
  low-pass at `derivative_cutoff`: a raw backward difference turns 1 mV of pot noise
  into tenths of a volt, around the break-away level, and the shaft stick-slips to a
  stop wherever the command last fell below it. Its reference is the plan's own joint
  velocity (not the set point's difference), so the table's motion is not damped and a
  step of the set point gives no kick.
- While the outputs are beyond what the D/A can deliver, integrating further only stores
  error to unwind later as overshoot, so the integral advances only when the output is
  inside the range or the error pulls it back in (conditional integration).
- While holding (the table's feedforward has ended), the motor's Coulomb friction
  (Tc R/Kt volts) is added in the direction the correction pushes, once the joint is
  outside its tolerance, so the integrator need not build the break-away torque alone.
  Tc < Ts: a sign flip of the correction by noise never breaks a stuck shaft free by
  itself; the P and I terms still supply the last (Ts − Tc) R/Kt.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from prctl.config import Motor
from prctl.config import Pid as PidGains


def friction_volts(motor: Motor) -> float:
    """The motor volts whose stall torque balances the Coulomb friction Tc."""
    return motor.Tc * motor.R / motor.Kt


@dataclass
class Pid:
    """PID on one joint. Gains in SI (V/rad or V/m and their I and D forms)."""

    kp: float
    ki: float
    kd: float
    dt: float
    #: motor volts the D/A can produce (its range times the amplifier's gain)
    u_low: float
    u_high: float
    #: the derivative filter's pole, exp(−2π fc dt): 0 is no filter
    smoothing: float = 0.0
    #: Coulomb-friction volts added while holding outside `tolerance` (0: none)
    friction: float = 0.0
    tolerance: float = 0.0
    integral: float = 0.0
    previous: float | None = None
    rate: float = 0.0

    @classmethod
    def from_gains(
        cls,
        gains: PidGains,
        motor: Motor,
        tolerance: float,
        dt: float,
        u_low: float,
        u_high: float,
    ) -> Pid:
        return cls(
            kp=gains.kp,
            ki=gains.ki,
            kd=gains.kd,
            dt=dt,
            u_low=u_low,
            u_high=u_high,
            smoothing=math.exp(-2.0 * math.pi * gains.derivative_cutoff * dt),
            friction=friction_volts(motor) if gains.friction_compensation else 0.0,
            tolerance=tolerance,
        )

    def step(
        self, setpoint: float, velocity: float, measured: float, feedforward: float, holding: bool
    ) -> float:
        """The motor volts for this tick: feedforward plus the correction (unclipped).

        `velocity` is the plan's joint velocity at this tick, the derivative's reference.
        """
        error = setpoint - measured
        if self.previous is not None:
            raw = (measured - self.previous) / self.dt
            self.rate = self.smoothing * self.rate + (1.0 - self.smoothing) * raw
        self.previous = measured
        fixed = feedforward + self.kp * error + self.kd * (velocity - self.rate)
        candidate = self.integral + error * self.dt
        if holding and abs(error) > self.tolerance:
            push = fixed - feedforward + self.ki * candidate
            fixed += math.copysign(self.friction, push) if push else 0.0
        u = fixed + self.ki * candidate
        inside = self.u_low < u < self.u_high
        unwinding = (u >= self.u_high and error < 0) or (u <= self.u_low and error > 0)
        if inside or unwinding:
            self.integral = candidate
            return u
        return fixed + self.ki * self.integral
