"""What each tick commands: the table's feedforward, plus the PID in `pid` mode.

The schedule runs the move's N + 1 table samples and then the settle ticks. During the
settle the feedforward is 0 V and the set point stays on the table's last sample: in
feedforward mode the outputs are therefore 0 V (as TRQJOHN.C left them); in pid mode
the PID holds the final set point, which is what lands a mismatched plant, and the
move's exit path zeroes the outputs after the settle.
"""

from __future__ import annotations

from dataclasses import dataclass

from prctl.config import RigConfig
from prctl.plan.inverse_model import CommandTable
from prctl.records.schema import MOVE, SETTLE, Mode
from prctl.runner.pid import Pid


@dataclass(frozen=True)
class Schedule:
    """Per tick k: joint set points and feedforward motor volts (plain lists: fast to index)."""

    theta_sp: list[float]
    xoa_sp: list[float]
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
            u_theta=table.theta.u.tolist() + [0.0] * hold,
            u_xoa=table.xoa.u.tolist() + [0.0] * hold,
            move_ticks=tr.ticks,
        )

    @property
    def ticks(self) -> int:
        return len(self.theta_sp)

    def phase(self, k: int) -> int:
        return MOVE if k < self.move_ticks else SETTLE


class ControlLaw:
    """Motor volts (before the amplifier's ½) for tick k from the measured joints."""

    def __init__(self, schedule: Schedule, pids: tuple[Pid, Pid] | None = None) -> None:
        self.schedule = schedule
        self.pids = pids

    @property
    def mode(self) -> Mode:
        return "feedforward" if self.pids is None else "pid"

    def command(self, k: int, theta: float, xoa: float) -> tuple[float, float]:
        s = self.schedule
        if self.pids is None:
            return s.u_theta[k], s.u_xoa[k]
        pid_theta, pid_xoa = self.pids
        return (
            pid_theta.step(s.theta_sp[k] - theta, s.u_theta[k]),
            pid_xoa.step(s.xoa_sp[k] - xoa, s.u_xoa[k]),
        )


def control_law(rig: RigConfig, table: CommandTable, settle_ticks: int, mode: Mode) -> ControlLaw:
    schedule = Schedule.from_table(table, settle_ticks)
    if mode == "feedforward":
        return ControlLaw(schedule)
    low, high = rig.daq.ao_range
    gain = rig.daq.amp_gain
    dt = rig.control.period
    return ControlLaw(
        schedule,
        (
            Pid.from_gains(rig.theta.pid, dt, low * gain, high * gain),
            Pid.from_gains(rig.xoa.pid, dt, low * gain, high * gain),
        ),
    )
