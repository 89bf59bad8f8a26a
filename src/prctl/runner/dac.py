"""Motor volts to D/A volts: the amplifier's gain undone, limited to the D/A range.

One place for both players of a table, the host's tick and the board-paced upload, so
that a clipped sample is clipped and counted the same way whoever keeps the time.
"""

from __future__ import annotations

from prctl.config import RigConfig


class DacScale:
    """D/A volts for a motor voltage on axis 0 (theta) or 1 (xoa); counts clipped samples."""

    def __init__(self, rig: RigConfig) -> None:
        self.amp = rig.daq.amp_gain
        self.low, self.high = rig.daq.ao_range
        self.clipped = [0, 0]

    def volts(self, axis: int, u: float) -> float:
        volts = u / self.amp
        if volts > self.high:
            self.clipped[axis] += 1
            return self.high
        if volts < self.low:
            self.clipped[axis] += 1
            return self.low
        return volts
