"""What each tick commands: the table's feedforward, plus the PID in `pid` mode.

The schedule runs the move's N + 1 table samples and then the settle ticks. During the
settle the feedforward is 0 V and the set point stays on the table's last sample: in
feedforward mode the outputs are therefore 0 V (as TRQJOHN.C left them) for the whole
settle time; in pid mode the PID holds the final set point, which is what lands a
mismatched plant, until both joints are within their tolerance (`Landing`) or the
settle time is up, and the move's exit path zeroes the outputs after it.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

from prctl.config import Axis, RigConfig
from prctl.plan.inverse_model import CommandTable
from prctl.records.schema import MOVE, SETTLE, Mode
from prctl.runner.outcome import FINAL_SAMPLES
from prctl.runner.pid import Pid
from prctl.runner.sensors import ai_lsb


@dataclass(frozen=True)
class Schedule:
    """Per tick k: joint set points, their planned velocities and feedforward motor volts
    (plain lists: fast to index)."""

    theta_sp: list[float]
    xoa_sp: list[float]
    theta_v: list[float]
    xoa_v: list[float]
    u_theta: list[float]
    u_xoa: list[float]
    move_ticks: int

    @classmethod
    def from_table(cls, table: CommandTable, settle_ticks: int) -> Schedule:
        tr = table.trajectory
        hold = settle_ticks  # ticks after the table: the last set point, 0 V feedforward
        return cls(
            theta_sp=tr.theta.tolist() + [float(tr.theta[-1])] * hold,
            xoa_sp=tr.xoa.tolist() + [float(tr.xoa[-1])] * hold,
            theta_v=tr.theta_v.tolist() + [0.0] * hold,
            xoa_v=tr.xoa_v.tolist() + [0.0] * hold,
            u_theta=table.theta.u.tolist() + [0.0] * hold,
            u_xoa=table.xoa.u.tolist() + [0.0] * hold,
            move_ticks=tr.ticks,
        )

    @property
    def ticks(self) -> int:
        return len(self.theta_sp)

    def phase(self, k: int) -> int:
        return MOVE if k < self.move_ticks else SETTLE


class Landing:
    """Whether a joint has landed: over the last `FINAL_SAMPLES` settle ticks (the window
    the final pose averages) its mean error is within `tolerance` and it drifted by less
    than half of it (the halves' means compared: single noisy samples would not do)."""

    def __init__(self, tolerance: float) -> None:
        self.tolerance = tolerance
        self.errors: deque[float] = deque(maxlen=FINAL_SAMPLES)

    def add(self, error: float) -> bool:
        errors = self.errors
        errors.append(error)
        if len(errors) < FINAL_SAMPLES:
            return False
        half = FINAL_SAMPLES // 2
        values = list(errors)
        first, second = sum(values[:half]) / half, sum(values[half:]) / (FINAL_SAMPLES - half)
        mean = sum(values) / FINAL_SAMPLES
        return abs(mean) <= self.tolerance and abs(second - first) <= self.tolerance / 2


class ControlLaw:
    """Motor volts (before the amplifier's ½) for tick k from the measured joints."""

    def __init__(
        self,
        schedule: Schedule,
        pids: tuple[Pid, Pid] | None = None,
        tolerances: tuple[float, float] = (0.0, 0.0),
    ) -> None:
        self.schedule = schedule
        self.pids = pids
        self.landing = (Landing(tolerances[0]), Landing(tolerances[1]))
        #: the tick the joints were found landed in the settle (pid mode), else None
        self.landed_at: int | None = None

    @property
    def mode(self) -> Mode:
        return "feedforward" if self.pids is None else "pid"

    @property
    def settled(self) -> bool:
        """True once the settle can end early: both joints landed (pid mode only)."""
        return self.landed_at is not None

    def command(self, k: int, theta: float, xoa: float) -> tuple[float, float]:
        s = self.schedule
        if self.pids is None:
            return s.u_theta[k], s.u_xoa[k]
        pid_theta, pid_xoa = self.pids
        theta_sp, xoa_sp = s.theta_sp[k], s.xoa_sp[k]
        holding = k >= s.move_ticks
        if holding:
            # both are fed every tick: each window must hold consecutive samples
            theta_in = self.landing[0].add(theta_sp - theta)
            if self.landing[1].add(xoa_sp - xoa) and theta_in and self.landed_at is None:
                self.landed_at = k
        return (
            pid_theta.step(theta_sp, s.theta_v[k], theta, s.u_theta[k], holding),
            pid_xoa.step(xoa_sp, s.xoa_v[k], xoa, s.u_xoa[k], holding),
        )


def tolerance(rig: RigConfig, axis: Axis) -> float:
    """The axis's landing tolerance: its config's, else one A/D count of its pot."""
    given = axis.pid.tolerance
    return abs(axis.sensor_gain) * ai_lsb(rig) if given is None else given


def control_law(rig: RigConfig, table: CommandTable, settle_ticks: int, mode: Mode) -> ControlLaw:
    schedule = Schedule.from_table(table, settle_ticks)
    if mode == "feedforward":
        return ControlLaw(schedule)
    low, high = rig.daq.ao_range
    gain = rig.daq.amp_gain
    dt = rig.control.period
    tolerances = (tolerance(rig, rig.theta), tolerance(rig, rig.xoa))
    pids = tuple(
        Pid.from_gains(axis.pid, axis.motor, tol, dt, low * gain, high * gain)
        for axis, tol in zip((rig.theta, rig.xoa), tolerances, strict=True)
    )
    return ControlLaw(schedule, (pids[0], pids[1]), tolerances)
