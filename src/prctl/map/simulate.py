"""Many moves played as `prctl run` plays one on `sim://`, in virtual time, at once.

Each tick does what `runner.tick.MoveTick` does for one move, for every move: read the
pots through the A/D, check them as `SafetyMonitor` does, command (the table's
feedforward, plus `BatchPid` in pid mode), clip to the D/A and write, then the plant
(`plant.batch.BatchPlant`) runs one period. A move ends where its run would: after
the settle, once landed (pid), or at the tick a safety check trips (`aborted`); its
final pose is then the mean of its last `FINAL_SAMPLES` readings, as `final_pose`.
The runner's other exits (board faults, a late loop) cannot happen in virtual time on a
noise-free simulated board.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from prctl.config import RigConfig
from prctl.map.pid_batch import BatchLanding, BatchPid
from prctl.plan.inverse_model import CommandTable
from prctl.plan.planner import Pose
from prctl.plant.batch import BatchPlant
from prctl.plant.electronics import Converter
from prctl.records.schema import Mode
from prctl.runner.control import control_law
from prctl.runner.outcome import FINAL_SAMPLES
from prctl.runner.safety import FROZEN_COUNTS, FROZEN_TICKS
from prctl.runner.sensors import ai_lsb

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

#: how a move ended: as `RunStatus` names it
COMPLETED, ABORTED = "completed", "aborted"


@dataclass(frozen=True)
class Played:
    """Per move: how it ended, its final pose (NaN for none) and whether each axis
    ever broke away during the table."""

    aborted: BoolArray
    theta: FloatArray
    xoa: FloatArray
    #: the tick after which it ended
    end_tick: NDArray[np.intp]
    moved_theta: BoolArray
    moved_xoa: BoolArray


def play_moves(
    rig: RigConfig,
    plants: Sequence[RigConfig],
    start: Pose,
    tables: Sequence[CommandTable],
    mode: Mode,
) -> Played:
    """Play `tables[m]` on `plants[m]` from `start` for each move m; the tables must
    share their length (one move time)."""
    n = len(tables)
    lengths = {t.trajectory.ticks for t in tables}
    if len(lengths) != 1:
        raise ValueError("the moves' tables must have one length")
    period = rig.control.period
    settle_ticks = round(rig.control.settle_time / period)
    laws = [control_law(rig, t, settle_ticks, mode) for t in tables]
    schedule = laws[0].schedule
    move_ticks, ticks = schedule.move_ticks, schedule.ticks
    u_theta = np.array([law.schedule.u_theta for law in laws])
    u_xoa = np.array([law.schedule.u_xoa for law in laws])
    theta_sp = np.array([law.schedule.theta_sp for law in laws])
    xoa_sp = np.array([law.schedule.xoa_sp for law in laws])
    theta_v = np.array([law.schedule.theta_v for law in laws])
    xoa_v = np.array([law.schedule.xoa_v for law in laws])
    pids = None
    landing = None
    if mode == "pid":
        first = laws[0]
        assert first.pids is not None
        pids = (BatchPid(first.pids[0], n), BatchPid(first.pids[1], n))
        landing = (
            BatchLanding(first.landing[0].tolerance, n),
            BatchLanding(first.landing[1].tolerance, n),
        )
    plant = BatchPlant(plants, [start] * n)
    dac = Converter(*rig.daq.ao_range, rig.daq.ao_bits)
    adc = Converter(*rig.daq.ai_range, rig.daq.ai_bits)
    ao_low, ao_high = rig.daq.ao_range
    amp = rig.daq.amp_gain
    kc1, off1 = rig.theta.sensor_gain, rig.theta.sensor_offset
    kc2, off2 = rig.xoa.sensor_gain, rig.xoa.sensor_offset
    guard = _Guard(rig, theta_sp, xoa_sp)
    readings_theta = np.full((n, ticks), np.nan)
    readings_xoa = np.full((n, ticks), np.nan)
    running = np.ones(n, dtype=np.bool_)
    aborted = np.zeros(n, dtype=np.bool_)
    end_tick = np.full(n, ticks - 1, dtype=np.intp)
    moved_theta = np.zeros(n, dtype=np.bool_)
    moved_xoa = np.zeros(n, dtype=np.bool_)
    for k in range(ticks):
        v1 = adc.convert_array((plant.theta - off1) / kc1)
        v3 = adc.convert_array((plant.xoa - off2) / kc2)
        theta = kc1 * v1 + off1
        xoa = kc2 * v3 + off2
        readings_theta[running, k] = theta[running]
        readings_xoa[running, k] = xoa[running]
        tripped = running & guard.trips(k, v1, v3, theta, xoa)
        if tripped.any():
            aborted |= tripped
            end_tick[tripped] = k
            running &= ~tripped
        if pids is None or landing is None:
            c_theta, c_xoa = u_theta[:, k], u_xoa[:, k]
        else:
            holding = k >= move_ticks
            if holding:
                theta_in = landing[0].add(theta_sp[:, k] - theta)
                landed = running & landing[1].add(xoa_sp[:, k] - xoa) & theta_in
                if landed.any():
                    end_tick[landed] = k
                    running &= ~landed
            c_theta = pids[0].step(theta_sp[:, k], theta_v[:, k], theta, u_theta[:, k], holding)
            c_xoa = pids[1].step(xoa_sp[:, k], xoa_v[:, k], xoa, u_xoa[:, k], holding)
        if not running.any():
            break
        # the loop's D/A clip (MoveTick._dac), then what the board's D/A makes of it
        ao0 = dac.convert_array(np.minimum(np.maximum(c_theta / amp, ao_low), ao_high))
        ao1 = dac.convert_array(np.minimum(np.maximum(c_xoa / amp, ao_low), ao_high))
        plant.advance(*plant.motor_volts(np.where(running, ao0, 0.0), np.where(running, ao1, 0.0)))
        if k < move_ticks:
            moved_theta |= ~plant.stuck_theta
            moved_xoa |= ~plant.stuck_xoa
    final_theta = np.empty(n)
    final_xoa = np.empty(n)
    for m in range(n):
        last = slice(max(0, end_tick[m] + 1 - FINAL_SAMPLES), end_tick[m] + 1)
        final_theta[m] = readings_theta[m, last].mean()
        final_xoa[m] = readings_xoa[m, last].mean()
    return Played(aborted, final_theta, final_xoa, end_tick, moved_theta, moved_xoa)


class _Guard:
    """`SafetyMonitor.check` over the moves (a move's rule: both set points brisk)."""

    def __init__(self, rig: RigConfig, theta_sp: FloatArray, xoa_sp: FloatArray) -> None:
        lsb = ai_lsb(rig)
        low, high = rig.daq.ai_range
        self.rails = (low + lsb, high - lsb)
        self.theta_travel = rig.theta.travel
        self.xoa_travel = rig.xoa.travel
        self.brisk = _brisk(theta_sp, 1.0 / (abs(rig.theta.sensor_gain) * lsb)) & _brisk(
            xoa_sp, 1.0 / (abs(rig.xoa.sensor_gain) * lsb)
        )
        n = theta_sp.shape[0]
        self.reading = (np.full(n, np.nan), np.full(n, np.nan))
        self.frozen = np.zeros(n, dtype=np.intp)

    def trips(
        self, k: int, v1: FloatArray, v3: FloatArray, theta: FloatArray, xoa: FloatArray
    ) -> BoolArray:
        """Which moves' checks trip at tick k (the pots' volts and the joints read)."""
        low, high = self.rails
        trip = ~((low < v1) & (v1 < high) & (low < v3) & (v3 < high))
        for value, (lo, hi) in ((theta, self.theta_travel), (xoa, self.xoa_travel)):
            trip |= ~((lo <= value) & (value <= hi))
        same = (v1 == self.reading[0]) & (v3 == self.reading[1])
        self.frozen = np.where(same, self.frozen + 1, 0)
        self.reading = (v1, v3)
        tripped: BoolArray = trip | ((self.frozen >= FROZEN_TICKS) & self.brisk[:, k])
        return tripped


def _brisk(setpoints: FloatArray, counts_per_unit: float) -> BoolArray:
    """Per move and tick k: did the set point move FROZEN_COUNTS or more since tick
    k - FROZEN_TICKS (`safety._brisk`)?"""
    brisk = np.zeros(setpoints.shape, dtype=np.bool_)
    moved = np.abs(setpoints[:, FROZEN_TICKS:] - setpoints[:, :-FROZEN_TICKS]) * counts_per_unit
    brisk[:, FROZEN_TICKS:] = moved >= FROZEN_COUNTS
    return brisk
