"""Per-tick checks that stop a move: pots on their rails, joints past travel, pots frozen.

A potentiometer on the A/D's rail means the position is unknown; a joint outside its
travel means the rig is leaving its safe range (e.g. a runaway). Both position
readings bit-for-bit unchanged for a while as both set points move is a sensor that
stopped reporting: the shaft of a real rig moving under its command changes at least
one reading, and the test is limited to both axes because one axis alone may stick
physically under the feedforward (SPEC.md §5) and the move should then finish and say so.
"""

from __future__ import annotations

from dataclasses import dataclass

from prctl.config import RigConfig
from prctl.errors import SafetyError
from prctl.runner.sensors import ai_lsb, pot_in_range

#: how long both pot readings may stay frozen while the set points move
FROZEN_TICKS = 25
#: how far (in A/D counts of the pot) a set point must move for a frozen reading to count
FROZEN_COUNTS = 4.0


@dataclass
class _Frozen:
    """One pot's reading and the set point when that reading last changed."""

    counts_per_unit: float
    volts: float = float("nan")
    setpoint: float = 0.0
    ticks: int = 0

    def update(self, volts: float, setpoint: float) -> bool:
        """True when the reading has been frozen while the set point moved."""
        if volts != self.volts:
            self.volts = volts
            self.setpoint = setpoint
            self.ticks = 0
            return False
        self.ticks += 1
        moved = abs(setpoint - self.setpoint) * self.counts_per_unit
        return self.ticks >= FROZEN_TICKS and moved >= FROZEN_COUNTS


class SafetyMonitor:
    def __init__(self, rig: RigConfig) -> None:
        self.rig = rig
        self.theta_travel = rig.theta.travel
        self.xoa_travel = rig.xoa.travel
        lsb = ai_lsb(rig)
        self._theta_frozen = _Frozen(1.0 / (abs(rig.theta.sensor_gain) * lsb))
        self._xoa_frozen = _Frozen(1.0 / (abs(rig.xoa.sensor_gain) * lsb))

    def check(
        self,
        t: float,
        theta_volts: float,
        xoa_volts: float,
        theta: float,
        xoa: float,
        theta_sp: float,
        xoa_sp: float,
    ) -> None:
        """Raise `SafetyError` naming what tripped at time `t` (s into the move)."""
        for name, volts in (("theta", theta_volts), ("xoa", xoa_volts)):
            if not pot_in_range(self.rig, volts):
                raise SafetyError(
                    f"{name} potentiometer reads {volts:+.3f} V at t={t:.2f} s, at the "
                    "A/D's limit: the position is unknown"
                )
        for name, value, (low, high), unit in (
            ("theta", theta, self.theta_travel, "rad"),
            ("xoa", xoa, self.xoa_travel, "m"),
        ):
            if not low <= value <= high:
                raise SafetyError(
                    f"{name} = {value:.5g} {unit} at t={t:.2f} s, outside its travel "
                    f"[{low:.5g}, {high:.5g}] {unit}"
                )
        theta_stuck = self._theta_frozen.update(theta_volts, theta_sp)
        xoa_stuck = self._xoa_frozen.update(xoa_volts, xoa_sp)
        if theta_stuck and xoa_stuck:
            raise SafetyError(
                f"both potentiometer readings frozen for {FROZEN_TICKS} ticks at t={t:.2f} s "
                "while both set points moved: a sensor stopped reporting"
            )
