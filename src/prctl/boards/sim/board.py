"""The simulated board (`sim://`): the plant physics behind the `Board` interface.

The plant follows the clock it shares with the control loop: each call first integrates
whole control periods up to `clock.now()` with the D/A outputs held (zero-order hold),
so a `VirtualClock` runs a move as fast as the CPU allows and a `MonotonicClock` paces
it in real time. The period grid is rounded to the nearest boundary, which absorbs a
real loop's jitter; while the plant is at rest (both shafts held, no voltage, current
or load) nothing can change, so the grid moves with the clock and the first write that
starts a move aligns it with the loop's ticks.

Signals go through the rig's converters: D/A volts clamped to the D/A range and rounded
to its resolution, the amplifier (gain, clipped at the supply), potentiometers
(volts = (joint - sensor_offset) / sensor_gain, plus seeded Gaussian noise) and the A/D's
range and resolution; A/D channels 0 and 2 read back the D/A outputs. The default noise
is 0 V: the default simulated board is a perfect model of the rig (docs/design.md §6), so what
a run on it shows is the open-loop physics and the converters' resolution, the same on
every run; studies and rehearsals add noise with `noise=`.
"""

from __future__ import annotations

import math
import random

from prctl.boards.base import BoardBase, BoardInfo, Inputs
from prctl.boards.registry import BoardUrl
from prctl.boards.sim.options import FORM, OPTIONS, SimOptions, parse_sim_options
from prctl.clock import Clock
from prctl.config import RigConfig
from prctl.errors import BoardError
from prctl.plant import Plant
from prctl.plant.electronics import Converter, motor_volts

__all__ = ["FORM", "OPTIONS", "SimBoard", "open_board"]

STALL_S = 0.03  # how long the `stall` fault blocks one board call


def open_board(url: BoardUrl, rig: RigConfig, clock: Clock) -> SimBoard:
    return SimBoard(rig, clock, parse_sim_options(url, rig))


class SimBoard(BoardBase):
    """A simulated DAQ board wired to the simulated rig (see the module's docstring)."""

    def __init__(self, rig: RigConfig, clock: Clock, options: SimOptions) -> None:
        self._rig = rig
        self._clock = clock
        self._options = options
        self._plant = Plant(options.plant, options.start)
        self._dac = Converter(*rig.daq.ao_range, rig.daq.ao_bits)
        self._adc = Converter(*rig.daq.ai_range, rig.daq.ai_bits)
        self._rng = random.Random(options.seed)
        self._opened = clock.now()
        self._t_plant = self._opened  # the plant's time: whole periods past the grid's anchor
        self._ao = (0.0, 0.0)  # what the D/A puts out
        self._motor_volts = (0.0, 0.0)
        self._frozen_pots: tuple[float, float] | None = None
        self._stalled = False
        self._runaway_started = False
        self._closed = False
        self._info = BoardInfo(
            backend="sim",
            product=f"simulated PR rig ({rig.name})",
            serial=f"sim-seed-{options.seed}",
            ai_channels=4,
            ao_channels=2,
            ai_range_v=rig.daq.ai_range,
            ao_range_v=rig.daq.ao_range,
            ai_bits=rig.daq.ai_bits,
            ao_bits=rig.daq.ao_bits,
        )

    @property
    def info(self) -> BoardInfo:
        return self._info

    @property
    def plant(self) -> Plant:
        """The simulated rig (read-only use: tests and what-if studies look inside)."""
        return self._plant

    def read_inputs(self) -> Inputs:
        self._call("ai-error", "the A/D read failed")
        pots = self._pot_volts()
        if self._due("stuck-pot") and self._frozen_pots is None:
            self._frozen_pots = pots
        if self._frozen_pots is not None:
            pots = self._frozen_pots
        adc = self._adc.convert
        return (adc(self._ao[0]), adc(pots[0]), adc(self._ao[1]), adc(pots[1]))

    def write_outputs(self, ao0_v: float, ao1_v: float) -> None:
        self._call("ao-error", "the D/A write failed")
        if not (math.isfinite(ao0_v) and math.isfinite(ao1_v)):
            raise BoardError(f"D/A values must be finite volts, got ({ao0_v!r}, {ao1_v!r})")
        self._ao = (self._dac.convert(ao0_v), self._dac.convert(ao1_v))
        self._motor_volts = motor_volts(self._options.plant, self._ao)

    def zero(self) -> None:
        """0 V on both D/A outputs: a D/A write like any other (`ao-error` fails it too)."""
        self.write_outputs(0.0, 0.0)

    def close(self) -> None:
        if not self._closed:
            super().close()

    def _release(self) -> None:
        self._closed = True

    def _call(self, failing: str, what: str) -> None:
        """What every read and write goes through: faults, then the plant catches up."""
        self._check_open()
        if self._due("stall") and not self._stalled:
            self._stalled = True
            self._clock.sleep_until(self._clock.now() + STALL_S)
        self._follow_clock()
        if self._due(failing):
            raise BoardError(self._fault_message(what))

    def _follow_clock(self) -> None:
        now = self._clock.now()
        fault = self._options.fault
        if fault is not None and fault.kind == "runaway" and not self._runaway_started:
            if now < self._opened + fault.at:
                self._advance_to(now)
                return
            self._advance_to(self._opened + fault.at)
            self._plant.load_theta = self._runaway_load()
            self._runaway_started = True
        self._advance_to(now)

    def _advance_to(self, t: float) -> None:
        if self._motor_volts == (0.0, 0.0) and self._plant.at_rest:
            self._t_plant = max(self._t_plant, t)
            return
        period = self._rig.control.period
        periods = round((t - self._t_plant) / period)
        if periods > 0:
            self._plant.advance(*self._motor_volts, periods * period)
            self._t_plant += periods * period

    def _runaway_load(self) -> float:
        """A load that drives theta toward its high travel limit as hard as the motor
        itself would at the full supply, stalled: no command in the D/A range holds it."""
        motor = self._options.plant.theta.motor
        return -motor.Kt * motor.supply / motor.R * motor.gear_ratio

    def _pot_volts(self) -> tuple[float, float]:
        theta, xoa = self._rig.theta, self._rig.xoa
        volts = (
            (self._plant.theta - theta.sensor_offset) / theta.sensor_gain,
            (self._plant.xoa - xoa.sensor_offset) / xoa.sensor_gain,
        )
        sigma = self._options.noise
        if sigma == 0.0:
            return volts
        return (volts[0] + self._rng.gauss(0.0, sigma), volts[1] + self._rng.gauss(0.0, sigma))

    def _due(self, kind: str) -> bool:
        fault = self._options.fault
        return (
            fault is not None
            and fault.kind == kind
            and self._clock.now() >= self._opened + fault.at
        )

    def _fault_message(self, what: str) -> str:
        fault = self._options.fault
        assert fault is not None
        return f"simulated fault: {what} (sim:// fault={fault.kind} at={fault.at:g} s)"

    def _check_open(self) -> None:
        if self._closed:
            raise BoardError("the simulated board is closed")
