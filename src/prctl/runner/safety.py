"""Per-tick checks that stop a move: pots on their rails, joints past travel, pots frozen.

A potentiometer on the A/D's rail means the position is unknown; a joint outside its
travel means the rig is leaving its safe range (e.g. a runaway). Both position readings
bit-for-bit unchanged for a quarter of a second while both set points move briskly is a
sensor that stopped reporting (or both axes jammed at once): the test needs both axes
because one alone may stick physically under the feedforward (docs/design.md §5), and the set
points' motion over that same quarter second because a slow move may stick both axes and
should then finish and say so. A run that drives one axis at a time (the identification
experiment) names the ticks itself instead: those where its command has left the shaft no
way to stay still for that quarter second.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from prctl.config import RigConfig
from prctl.errors import SafetyError
from prctl.runner.control import Schedule
from prctl.runner.sensors import ai_lsb, pot_in_range

#: how long both pot readings may stay frozen while the set points move
FROZEN_TICKS = 25
#: how far (in A/D counts of its pot) each set point must move over those ticks
FROZEN_COUNTS = 4.0


def _brisk(setpoints: list[float], counts_per_unit: float) -> list[bool]:
    """Per tick k: did the set point move FROZEN_COUNTS or more since tick k − FROZEN_TICKS?"""
    return [
        k >= FROZEN_TICKS
        and abs(setpoints[k] - setpoints[k - FROZEN_TICKS]) * counts_per_unit >= FROZEN_COUNTS
        for k in range(len(setpoints))
    ]


class SafetyMonitor:
    def __init__(
        self,
        rig: RigConfig,
        schedule: Schedule,
        must_move: Sequence[bool] | Callable[[int], bool] | None = None,
    ) -> None:
        """`must_move`: per tick, whether frozen readings there mean a dead sensor (the
        ticks after it do not), or a function of the tick that says so as the run goes;
        None for a move's rule, both set points moving briskly."""
        self.rig = rig
        self.theta_travel = rig.theta.travel
        self.xoa_travel = rig.xoa.travel
        if must_move is None:
            lsb = ai_lsb(rig)
            theta = _brisk(schedule.theta_sp, 1.0 / (abs(rig.theta.sensor_gain) * lsb))
            xoa = _brisk(schedule.xoa_sp, 1.0 / (abs(rig.xoa.sensor_gain) * lsb))
            brisk = [a and b for a, b in zip(theta, xoa, strict=True)]
            self._brisk: Callable[[int], bool] = brisk.__getitem__
            self._driven = "both set points moved"
        else:
            if not callable(must_move):
                given = list(must_move) + [False] * (schedule.ticks - len(must_move))
                must_move = given.__getitem__
            self._brisk = must_move
            self._driven = "an axis was driven well past break-away"
        self._reading = (float("nan"), float("nan"))
        self._frozen = 0

    def check(
        self, k: int, t: float, theta_volts: float, xoa_volts: float, theta: float, xoa: float
    ) -> None:
        """Raise `SafetyError` naming what tripped at tick k, `t` s into the move."""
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
        reading = (theta_volts, xoa_volts)
        if reading == self._reading:
            self._frozen += 1
        else:
            self._reading = reading
            self._frozen = 0
        if self._frozen >= FROZEN_TICKS and self._brisk(k):
            raise SafetyError(
                f"both potentiometer readings unchanged for {FROZEN_TICKS} ticks at "
                f"t={t:.2f} s while {self._driven}: a sensor stopped reporting, or "
                "both axes are jammed"
            )
