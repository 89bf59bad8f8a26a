"""A test double of a board: scripted joints, recorded writes, injectable faults.

The potentiometers report `joints(t)` (t on the board's clock) through the rig's sensor
gains; channels 0 and 2 read back the last D/A write, as the rig's loop-back wiring.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

from prctl.boards.base import BoardBase, BoardInfo, Inputs
from prctl.clock import Clock
from prctl.config import RigConfig
from prctl.errors import BoardError

Joints = Callable[[float], tuple[float, float]]


@dataclass
class Faults:
    """Counts are 0-based call numbers of `read_inputs` / `write_outputs`."""

    read_error_at: int | None = None
    write_error_at: int | None = None
    #: read calls that take `stall_s` of the clock's time
    stall_reads: frozenset[int] = frozenset()
    stall_s: float = 0.03
    #: how many `zero` calls fail before one succeeds
    zero_failures: int = 0


@dataclass
class FakeBoard(BoardBase):
    rig: RigConfig
    clock: Clock
    joints: Joints
    faults: Faults = field(default_factory=Faults)
    reads: int = 0
    writes: list[tuple[float, float, float]] = field(default_factory=list)
    zeros: int = 0
    closed: bool = False
    last: tuple[float, float] = (0.0, 0.0)

    @property
    def info(self) -> BoardInfo:
        return BoardInfo(
            backend="fake",
            product="test double",
            serial="0",
            ai_channels=4,
            ao_channels=2,
            ai_range_v=self.rig.daq.ai_range,
            ao_range_v=self.rig.daq.ao_range,
            ai_bits=self.rig.daq.ai_bits,
            ao_bits=self.rig.daq.ao_bits,
        )

    def read_inputs(self) -> Inputs:
        n = self.reads
        self.reads += 1
        if n == self.faults.read_error_at:
            raise BoardError("injected A/D failure")
        if n in self.faults.stall_reads:
            self.clock.sleep_until(self.clock.now() + self.faults.stall_s)
        theta, xoa = self.joints(self.clock.now())
        rig = self.rig
        v1 = (theta - rig.theta.sensor_offset) / rig.theta.sensor_gain
        v3 = (xoa - rig.xoa.sensor_offset) / rig.xoa.sensor_gain
        return (self.last[0], v1, self.last[1], v3)

    def write_outputs(self, ao0_v: float, ao1_v: float) -> None:
        if len(self.writes) == self.faults.write_error_at:
            self.writes.append((self.clock.now(), float("nan"), float("nan")))
            raise BoardError("injected D/A failure")
        self.writes.append((self.clock.now(), ao0_v, ao1_v))
        self.last = (ao0_v, ao1_v)

    def zero(self) -> None:
        self.zeros += 1
        if self.zeros <= self.faults.zero_failures:
            raise BoardError("injected failure of the zero write")
        self.last = (0.0, 0.0)

    def _release(self) -> None:
        self.closed = True
