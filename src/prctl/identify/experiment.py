"""The identification experiment as a run: the adaptive excitation as the runner's control law.

The runner plays a table; this experiment's commands are decided on the readings as it
goes (`excitation`), so it hands the runner a law of its own (`ExcitationLaw`, ticking on
the measured joints) on a table that is only a frame: as long as the experiment can last,
its planned joints the start pose held (there is no prediction to show) and its picture
point the tip itself (target 0, 0: there is no picture to bring under the camera). The law
ends the run once every axis is done. The runner gives it everything a move has:
confirmation, travel, pot-range and deadline checks, frozen pots where the law says the
shaft must move, faults, signals, zeroing and the record, marked `kind: identify` with the
segments the fit needs (filled in as they are played).
"""

from __future__ import annotations

import numpy as np

from prctl.boards.base import Board
from prctl.clock import Clock
from prctl.config import RigConfig
from prctl.identify.excitation import (
    Axis,
    AxisExcitation,
    Play,
    Stretch,
    bound_ticks,
    check_room,
)
from prctl.plan.inverse_model import AxisCommand, CommandTable
from prctl.plan.planner import Trajectory, tip
from prctl.records.schema import IdentifyMeta, StretchMeta
from prctl.runner import AbortRequest, MoveOptions, Prepared, RunResult, Target, run_table
from prctl.runner.control import ControlLaw, Schedule
from prctl.runner.progress import ProgressCallback
from prctl.runner.safety import FROZEN_TICKS
from prctl.runner.start import StartPose

#: the picture point is the tip: no picture offset
TARGET = Target(0.0, 0.0)


def frame_table(rig: RigConfig, start: StartPose, ticks: int) -> CommandTable:
    """`ticks` ticks of the start pose held at 0 V: the frame the law's commands fill."""
    period = rig.control.period
    t = np.arange(ticks, dtype=np.float64) * period
    theta = np.full(ticks, start.pose.theta)
    xoa = np.full(ticks, start.pose.xoa)
    path = Trajectory.differenced(t, theta, xoa, tip(rig.geometry, theta, xoa), period)
    zeros = np.zeros(ticks)
    idle = AxisCommand(w=zeros, alpha=zeros, u=zeros, dac=zeros, clipped=0)
    return CommandTable(trajectory=path, theta=idle, xoa=idle)


def stretch_meta(stretch: Stretch) -> StretchMeta:
    return {
        "axis": stretch.axis,
        "direction": stretch.direction,
        "start": stretch.start,
        "stop": stretch.stop,
        "ramp_stop": stretch.ramp_stop,
        "square_start": stretch.square_start,
        "breakaway_dac_v": stretch.breakaway_dac,
        "holds_dac_v": stretch.holds_dac,
        "holds_ended": stretch.holds_ended,
        "holds_s": stretch.holds_s,
    }


class ExcitationLaw(ControlLaw):
    """Each axis's excitation in turn, the other at 0 V; `settled` once all are done.

    `identify` (the record's meta) is filled in as each axis ends: its segment (the ticks
    it was driven in) and its stretches (what each ramp saw, how each hold ended).
    """

    def __init__(
        self, rig: RigConfig, schedule: Schedule, start: StartPose, axes: tuple[Axis, ...]
    ) -> None:
        super().__init__(schedule)
        self.amp = rig.daq.amp_gain
        self.start = start
        self.tick = [0]
        self.pending = [AxisExcitation(rig, axis, self.tick) for axis in axes]
        self.current: AxisExcitation | None = None
        self.play: Play | None = None
        self.segment_start = 0
        self.done = False
        self.identify: IdentifyMeta = {"segments": [], "stretches": []}

    @property
    def settled(self) -> bool:
        return self.done

    def must_move(self, _tick: int) -> bool:
        """Whether the driven axis has been commanded past `MUST_MOVE` times the break-away
        it showed for the last `FROZEN_TICKS` (the tick's reading comes before its command)."""
        return self.current is not None and self.current.driven_ticks >= FROZEN_TICKS

    def _next_axis(self, k: int) -> None:
        if self.current is not None:
            axis = self.current.axis
            self.identify["segments"].append({"axis": axis, "start": self.segment_start, "stop": k})
            self.identify["stretches"] += [stretch_meta(s) for s in self.current.stretches]
        if not self.pending:
            self.current, self.play, self.done = None, None, True
            return
        self.current = self.pending.pop(0)
        self.segment_start = k
        self.play = self.current.play(getattr(self.start.pose, self.current.axis))
        next(self.play)

    def command(self, k: int, theta: float, xoa: float) -> tuple[float, float]:
        self.tick[0] = k
        if k == 0:
            self._next_axis(0)
        while self.play is not None and self.current is not None:
            reading = theta if self.current.axis == "theta" else xoa
            try:
                volts = self.play.send(reading) * self.amp
            except StopIteration:
                self._next_axis(k)
                continue
            return (volts, 0.0) if self.current.axis == "theta" else (0.0, volts)
        return 0.0, 0.0


def run_experiment(
    rig: RigConfig,
    board: Board,
    clock: Clock,
    axes: tuple[Axis, ...],
    options: MoveOptions,
    *,
    abort: AbortRequest | None = None,
    progress: ProgressCallback | None = None,
) -> RunResult:
    """Measure the start pose, check the joints have room, and play the experiment."""

    def plan(start: StartPose) -> Prepared:
        check_room(rig, start.pose, axes)
        table = frame_table(rig, start, bound_ticks(rig, axes))
        law = ExcitationLaw(rig, Schedule.from_table(table, 0), start, axes)
        return Prepared(table, TARGET, law.identify, law.must_move, law)

    return run_table(
        rig, board, clock, plan, options, kind="identify", abort=abort, progress=progress
    )
