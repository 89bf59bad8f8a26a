"""The analog path around the plant: D/A and A/D converters and the power amplifier.

Converters follow the MCC convention for bipolar ranges: `2**bits` codes of
(high - low) / 2**bits volts from `low`, so 0 V is a code and `high` is one LSB short.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from prctl.config import RigConfig

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class Converter:
    """A D/A or A/D converter: clamps to its range and rounds to its resolution."""

    low: float
    high: float
    bits: int

    @property
    def lsb(self) -> float:
        return (self.high - self.low) / (1 << self.bits)

    def convert(self, volts: float) -> float:
        """The volts the converter actually produces (D/A) or reports (A/D)."""
        # clamped before it is divided, so that 1e308 V (a damaged record) is full scale
        clamped = min(max(volts, self.low), self.high)
        code = min(round((clamped - self.low) / self.lsb), (1 << self.bits) - 1)
        return self.low + code * self.lsb

    def convert_array(self, volts: FloatArray) -> FloatArray:
        """`convert` of every element (numpy's rounding, like Python's, is half to even)."""
        clamped = np.minimum(np.maximum(volts, self.low), self.high)
        code = np.minimum(np.round((clamped - self.low) / self.lsb), (1 << self.bits) - 1)
        converted: FloatArray = self.low + code * self.lsb
        return converted


def amplifier(dac_volts: float, gain: float, supply: float) -> float:
    """The motor terminal voltage: the D/A output times the gain, clipped at the supply."""
    return min(max(gain * dac_volts, -supply), supply)


def motor_volts(rig: RigConfig, dac_out: tuple[float, float]) -> tuple[float, float]:
    """Both motors' terminal volts for the D/A outputs (theta, xoa), through the amplifier."""
    gain = rig.daq.amp_gain
    return (
        amplifier(dac_out[0], gain, rig.theta.motor.supply),
        amplifier(dac_out[1], gain, rig.xoa.motor.supply),
    )
