"""The identification experiment's D/A table: what makes each axis's motor parameters show.

One axis at a time, the other at 0 V. Each axis plays four copies of one segment, in the
directions + − − + so the joint visits both sides of its start and comes back:

- a quick ramp to half the config's break-away volts, then a slow ramp (0.5 % of the
  break-away volts per tick) up to 1.6 times it: the tick at which the shaft lets go is Ts
  to the D/A's resolution, for a rig whose Ts lies anywhere from 0.5 to 1.6 times the
  config's;
- holds at three running speeds joined by steps: the steady speeds give Coulomb friction
  and the damping, the steps' transients (a few tau_m) the inertia;
- a ramp back to 0 V, where the shaft slows and sticks (Coulomb friction at low speed),
  and a rest;
- a square wave about the spot where it stopped, reversing every few tau_m: each reversal
  is a large speed step with little travel, which is what shows the inertia when tau_m is
  only a tick or two (the model rig's);
- a rest.

The hold times are scaled, from twice the nominal down to a quarter, to the longest whose
path by the config's model of the rig stays within `TRAVEL_SHARE` of the room the joint
has on its nearer side (long holds pin down Tc against D; the rig may move more than its
config predicts, and the runner's travel check stays the backstop). Pure: the only
simulation is the plant model of the config.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from prctl.config import RigConfig
from prctl.errors import ConfigError
from prctl.plan.planner import Pose

FloatArray = NDArray[np.float64]
Axis = Literal["theta", "xoa"]
AXES: tuple[Axis, ...] = ("theta", "xoa")

#: (D/A volts in units of the config's break-away volts at the segment's end, seconds)
#: pieces joined by straight lines; "hold" pieces have their durations scaled
QUICK = (0.5, 0.2)
SLOW = (1.6, 2.2)
HOLDS = ((1.6, 0.4), (3.5, 0.4), (1.0, 0.4))
RAMP_DOWN = 0.6  # s, from the last hold to 0 V
REST = 0.5  # s at 0 V after each segment: the shaft is stuck again before the next
#: the square wave's level (break-away volts), its half period and how many periods
SQUARE = (2.4, 0.06, 6)
#: the joint may use this share of the room between its start and its nearer travel limit
TRAVEL_SHARE = 0.4
#: hold-time scales tried in turn, longest first (the longest where the travel allows)
HOLD_SCALES = (2.0, 1.0, 0.5, 0.25)
DIRECTIONS = (1.0, -1.0, -1.0, 1.0)


@dataclass(frozen=True)
class Segment:
    """Ticks [start, stop) of the table in which `axis` is excited (the other at 0 V)."""

    axis: Axis
    start: int
    stop: int


@dataclass(frozen=True)
class Excitation:
    """The whole table, tick by tick, and which ticks belong to which axis."""

    dac_theta: FloatArray
    dac_xoa: FloatArray
    segments: tuple[Segment, ...]
    #: per axis: the hold-time scale used and the break-away D/A volts it was built on
    hold_scale: dict[str, float]
    breakaway_dac: dict[str, float]

    @property
    def ticks(self) -> int:
        return int(self.dac_theta.size)


def breakaway_dac(rig: RigConfig, axis: Axis) -> float:
    """The D/A volts whose motor voltage, with the shaft at rest, makes Kt i = Ts."""
    motor = getattr(rig, axis).motor
    return float(motor.Ts * motor.R / motor.Kt / rig.daq.amp_gain)


def segment_shape(period: float, hold_scale: float) -> FloatArray:
    """One segment's D/A volts per tick, in units of the break-away volts, direction +."""
    points = [(0.0, 0.0)]
    for level, duration in (QUICK, SLOW):
        points.append((points[-1][0] + duration, level))
    for level, duration in HOLDS:
        # a step to the level (one tick), then the hold
        points.append((points[-1][0] + period, level))
        points.append((points[-1][0] + duration * hold_scale, level))
    points.append((points[-1][0] + RAMP_DOWN, 0.0))
    points.append((points[-1][0] + REST, 0.0))
    times, levels = np.array(points).T
    ticks = np.arange(round(times[-1] / period), dtype=np.float64) * period
    ramps = np.interp(ticks, times, levels)
    level, half, periods = SQUARE
    half_ticks = round(half / period)
    square = np.tile(np.repeat([level, -level], half_ticks), periods)
    rest = np.zeros(round(REST / period))
    return np.concatenate([ramps, square, rest])


def axis_table(rig: RigConfig, axis: Axis, hold_scale: float) -> FloatArray:
    """The axis's four segments' D/A volts, clipped to the D/A's range."""
    shape = segment_shape(rig.control.period, hold_scale) * breakaway_dac(rig, axis)
    low, high = rig.daq.ao_range
    volts = np.concatenate([direction * shape for direction in DIRECTIONS])
    return np.asarray(np.clip(volts, low, high), dtype=np.float64)


def _excursion(rig: RigConfig, axis: Axis, start: Pose, dac: FloatArray) -> tuple[float, float]:
    """The config model's lowest and highest joint over the axis's table."""
    from prctl.plant.playback import simulate_dac

    zeros = np.zeros_like(dac)
    run = simulate_dac(rig, start, *((dac, zeros) if axis == "theta" else (zeros, dac)))
    joint = run.theta if axis == "theta" else run.xoa
    return float(joint.min()), float(joint.max())


def _fitting_table(rig: RigConfig, axis: Axis, start: Pose) -> tuple[FloatArray, float]:
    """The longest-held table whose predicted path keeps within its share of the travel."""
    low, high = getattr(rig, axis).travel
    here = getattr(start, axis)
    room = TRAVEL_SHARE * min(here - low, high - here)
    unit = "rad" if axis == "theta" else "m"
    needed = float("inf")
    for scale in HOLD_SCALES:
        dac = axis_table(rig, axis, scale)
        lowest, highest = _excursion(rig, axis, start, dac)
        needed = max(here - lowest, highest - here)
        if needed <= room:
            return dac, scale
    raise ConfigError(
        f"{axis} = {here:.4g} {unit} is too near its travel [{low:.4g}, {high:.4g}] {unit} "
        f"for the experiment, which needs ±{needed / TRAVEL_SHARE:.3g} {unit} of room; move "
        "the joint toward the middle of its travel",
        key=f"{axis}.travel",
    )


def design(rig: RigConfig, start: Pose, axes: tuple[Axis, ...] = AXES) -> Excitation:
    """The experiment for `axes`, in turn, from the measured start pose."""
    parts: dict[Axis, FloatArray] = {}
    scales: dict[str, float] = {}
    for axis in axes:
        parts[axis], scales[axis] = _fitting_table(rig, axis, start)
    segments = []
    tick = 0
    for axis in axes:
        segments.append(Segment(axis, tick, tick + parts[axis].size))
        tick += parts[axis].size
    columns = {axis: np.zeros(tick) for axis in AXES}
    for segment in segments:
        columns[segment.axis][segment.start : segment.stop] = parts[segment.axis]
    return Excitation(
        dac_theta=columns["theta"],
        dac_xoa=columns["xoa"],
        segments=tuple(segments),
        hold_scale=scales,
        breakaway_dac={axis: breakaway_dac(rig, axis) for axis in axes},
    )
