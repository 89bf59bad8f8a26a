"""From potentiometer volts to joints (docs/design.md §7.1): theta = Kc1·V1 + offset, xoa alike."""

from __future__ import annotations

from prctl.config import RigConfig
from prctl.plan.planner import Pose

#: the A/D channels (in `Inputs` order) that carry the two potentiometers
THETA_POT = 1
XOA_POT = 3


def pose_from_volts(rig: RigConfig, theta_volts: float, xoa_volts: float) -> Pose:
    return Pose(
        theta=rig.theta.sensor_gain * theta_volts + rig.theta.sensor_offset,
        xoa=rig.xoa.sensor_gain * xoa_volts + rig.xoa.sensor_offset,
    )


def ai_lsb(rig: RigConfig) -> float:
    """One count of the A/D, in volts."""
    low, high = rig.daq.ai_range
    return (high - low) / float(2**rig.daq.ai_bits)


def pot_in_range(rig: RigConfig, volts: float) -> bool:
    """False when a reading sits on (or past) the A/D's rails: the position is unknown."""
    low, high = rig.daq.ai_range
    margin = ai_lsb(rig)
    return low + margin < volts < high - margin
