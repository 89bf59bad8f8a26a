"""A per-axis PID on the joint error, in motor volts, that does not wind up.

Seed Appendix D adds `PID(setpoint − measured)` to the feedforward before the
amplifier's ½ and the D/A's clip. While that sum is beyond what the D/A can deliver,
integrating further only stores error to unwind later as overshoot, so the integral
advances only when the output is inside the range or the error pulls it back in
(conditional integration).
"""

from __future__ import annotations

from dataclasses import dataclass

from prctl.config import Pid as PidGains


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
    integral: float = 0.0
    previous_error: float | None = None

    @classmethod
    def from_gains(cls, gains: PidGains, dt: float, u_low: float, u_high: float) -> Pid:
        return cls(kp=gains.kp, ki=gains.ki, kd=gains.kd, dt=dt, u_low=u_low, u_high=u_high)

    def step(self, error: float, feedforward: float) -> float:
        """The motor volts for this tick: feedforward plus the correction (unclipped)."""
        derivative = 0.0
        if self.previous_error is not None:
            derivative = (error - self.previous_error) / self.dt
        self.previous_error = error
        fixed = feedforward + self.kp * error + self.kd * derivative
        candidate = self.integral + error * self.dt
        u = fixed + self.ki * candidate
        inside = self.u_low < u < self.u_high
        unwinding = (u >= self.u_high and error < 0) or (u <= self.u_low and error > 0)
        if inside or unwinding:
            self.integral = candidate
            return u
        return fixed + self.ki * self.integral
