"""Play a D/A table through the plant, as the control loop would, without a board."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from prctl.config import RigConfig
from prctl.plan.planner import Pose
from prctl.plant.coupled import DEFAULT_STEP, Plant
from prctl.plant.electronics import Converter, motor_volts

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class SimRun:
    """Joints at the start of each tick (as the loop reads them), then the final state."""

    t: FloatArray
    theta: FloatArray
    xoa: FloatArray

    @property
    def final(self) -> Pose:
        return Pose(theta=float(self.theta[-1]), xoa=float(self.xoa[-1]))


def simulate_dac(
    rig: RigConfig,
    start: Pose,
    dac_theta: Sequence[float] | FloatArray,
    dac_xoa: Sequence[float] | FloatArray,
    *,
    settle_ticks: int = 0,
    step: float = DEFAULT_STEP,
) -> SimRun:
    """Play D/A volts (the amplifier's input), one value per control period, then
    `settle_ticks` periods at 0 V.

    Each value goes through the D/A (clamped to its range, rounded to its resolution)
    and the amplifier, exactly as the simulated board plays it.
    """
    if len(dac_theta) != len(dac_xoa):
        raise ValueError(f"dac_theta has {len(dac_theta)} values but dac_xoa {len(dac_xoa)}")
    commands = [(float(a), float(b)) for a, b in zip(dac_theta, dac_xoa, strict=True)]
    plant = Plant(rig, start, step=step)
    dac = Converter(*rig.daq.ao_range, rig.daq.ao_bits)
    period = rig.control.period
    commands += [(0.0, 0.0)] * settle_ticks
    ticks = len(commands)
    theta = np.empty(ticks + 1)
    xoa = np.empty(ticks + 1)
    for k, (d_theta, d_xoa) in enumerate(commands):
        theta[k], xoa[k] = plant.theta, plant.xoa
        plant.advance(*motor_volts(rig, (dac.convert(d_theta), dac.convert(d_xoa))), period)
    theta[ticks], xoa[ticks] = plant.theta, plant.xoa
    return SimRun(t=np.arange(ticks + 1, dtype=np.float64) * period, theta=theta, xoa=xoa)
