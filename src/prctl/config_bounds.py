"""The sane bounds of every rig-config value, and the rules for names that become paths.

One table, in SI, so that `check-config`, `run`, the service and the docs state the same
limits: wide enough for any bench rig of this kind, narrow enough that a typo (`1e-300`,
`inf`, a unit off by 10**6) is refused when the config is read instead of failing at run time.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Final

from prctl.text import shown


@dataclass(frozen=True)
class Bound:
    """An allowed closed range, in SI; `signed`: either sign, the range bounds the size."""

    low: float
    high: float
    signed: bool = False

    def check(self, value: float, unit: str) -> None:
        size = abs(value) if self.signed else value
        if not self.low <= size <= self.high:
            number = f"{value:.6g}" if isinstance(value, float) else shown(value)
            number += f" {unit}" if unit else ""
            raise ValueError(f"{number} is outside the allowed range {self.text(unit)}")

    def text(self, unit: str) -> str:
        interval = f"[{self.low:g}, {self.high:g}]{f' {unit}' if unit else ''}"
        return f"{interval} in size, either sign" if self.signed else interval


#: The sane bounds of every config value, in SI (the unit each is written in follows it).
#: Wide enough for any bench rig of this kind, narrow enough that a typo (`1e-300`, `inf`,
#: a unit off by 10**6) is refused by `check-config` instead of failing at run time. The
#: time bounds are the loop's: a 1-100 ms period, a move and a settle of at most 60 s
#: (the sample buffer is sized by them before the move) and at most 10 000 start samples.
#: the longest move anything accepts (a config, the command line, the service's API)
MAX_MOVE_TIME_S: Final = 60.0
BOUNDS: Final[dict[str, Bound]] = {
    "length": Bound(1e-4, 10.0),  # m: l1, l2
    "position": Bound(-10.0, 10.0),  # m: x_camera, xoa_home, xoa offset and travel
    "radius": Bound(1e-5, 1.0),  # m: the pinion's equivalent radius
    "angle": Bound(-100.0, 100.0),  # rad: theta offset and travel (a 10-turn pot is 63 rad)
    "mass": Bound(1e-6, 1e3),  # kg
    "inertia": Bound(1e-12, 1e2),  # kg*m**2
    "resistance": Bound(1e-3, 1e4),  # ohm
    "inductance": Bound(1e-7, 10.0),  # H
    "torque_constant": Bound(1e-6, 1e2),  # N*m/A
    "back_emf": Bound(1e-6, 1e2),  # V*s/rad
    "damping": Bound(0.0, 1e2),  # N*m*s/rad
    "friction": Bound(0.0, 1e3),  # N*m: Tc, Ts
    "stribeck_velocity": Bound(1e-4, 1e4),  # rad/s
    "supply": Bound(0.1, 1e3),  # V
    "peak_current": Bound(1e-4, 1e3),  # A
    "gear_ratio": Bound(1e-2, 1e5),  # motor turns per joint turn
    "theta_sensor_gain": Bound(1e-6, 1e2, signed=True),  # rad/V
    "xoa_sensor_gain": Bound(1e-9, 1.0, signed=True),  # m/V
    "pid_gain": Bound(0.0, 1e9),  # V per rad or m (per s, times s)
    "cutoff": Bound(0.1, 1e4),  # Hz: the PID's derivative filter
    "angle_tolerance": Bound(1e-7, 1.0),  # rad: where the settle counts theta as landed
    "position_tolerance": Bound(1e-9, 0.1),  # m: the same for xoa
    "volts": Bound(-100.0, 100.0),  # V: the A/D and D/A ranges
    "amp_gain": Bound(1e-2, 1e3),  # the amplifier's volts per D/A volt
    "bits": Bound(8, 24),  # the converters' resolution
    "channel": Bound(0, 255),
    "period": Bound(1e-3, 0.1),  # s
    "move_time": Bound(2e-3, MAX_MOVE_TIME_S),  # s
    "settle_time": Bound(0.0, 60.0),  # s
    "start_samples": Bound(1, 10_000),
    "stiction_ticks": Bound(0, 1_000),
    "max_overruns_in_row": Bound(1, 1_000),
    "max_gap": Bound(2e-3, 10.0),  # s: the longest a move may go without a tick
}
#: a rig name becomes a directory name (the runs dir, the service's socket)
NAME_PATTERN = re.compile(r"[A-Za-z0-9_-][A-Za-z0-9._-]{0,63}")
NAME_RULE = "1 to 64 of A-Z a-z 0-9 . _ -, not starting with '.'"
MAX_DESCRIPTION = 500
MAX_BOARD_URL = 256
