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
from typing import NoReturn

import numpy as np
from numpy.typing import NDArray

from prctl.boards.backend import Capabilities, FoundBoard
from prctl.boards.base import BoardBase, BoardInfo, Inputs
from prctl.boards.paced import check_table
from prctl.boards.registry import BoardUrl
from prctl.boards.sim.faults import FAULTS, Hook
from prctl.boards.sim.options import SimOptions, parse_sim_options
from prctl.boards.sim.paced import SimPlayback
from prctl.clock import Clock
from prctl.config import RigConfig
from prctl.errors import BoardError
from prctl.plant import Plant
from prctl.plant.electronics import Converter, motor_volts

#: a simulation, on the clock it is given: a `VirtualClock` runs a move as fast as it goes;
#: it paces a table on its own clock when its URL says `pacing=board`
CAPABILITIES = Capabilities(simulated=True, follows_clock=True, pacing=True)
#: why a `sim://` without `pacing=board` cannot pace
NO_SIM_PACER = "sim:// has no pacer unless its URL gives it one (sim://?pacing=board)"


def open_board(url: BoardUrl, rig: RigConfig, clock: Clock) -> SimBoard:
    return SimBoard(rig, clock, parse_sim_options(url, rig))


def discover(rig: RigConfig) -> list[FoundBoard]:
    del rig  # any rig has its simulator
    description = "the simulated board: the rig's plant physics, no hardware"
    return [
        FoundBoard("sim", "sim://", description, cannot_pace=NO_SIM_PACER),
        FoundBoard("sim", "sim://?pacing=board", description + ", with a pacer", cannot_pace=None),
    ]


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
        fault = options.fault
        self._fault = None if fault is None else FAULTS[fault.kind]
        self._fault_at = math.inf if fault is None else self._opened + fault.at
        self._fault_acted = False
        self._playback: SimPlayback | None = None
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

    @property
    def plant_rig(self) -> RigConfig:
        """The rig as the plant is (the rig itself unless a plant overlay is given)."""
        return self._options.plant

    def read_inputs(self) -> Inputs:
        self._refuse_while_playing("read the A/D")
        self._call(Hook.READ)
        return self._scan()

    def write_outputs(self, ao0_v: float, ao1_v: float) -> None:
        self._refuse_while_playing("write the D/A")
        self._call(Hook.WRITE)
        self._set_outputs(ao0_v, ao1_v)

    def zero(self) -> None:
        """0 V on both D/A outputs: a D/A write like any other (`ao-error` fails it too);
        a table playing is stopped first."""
        if self._playback is not None:
            self._playback.stop()
            self._playback = None
            return
        self.write_outputs(0.0, 0.0)

    # paced playback (`sim.paced`)

    def pacing_refusal(self, period_s: float, samples: int) -> str | None:
        if not self._options.pacer:
            return NO_SIM_PACER
        if not (math.isfinite(period_s) and period_s > 0 and samples > 0):
            return f"cannot pace {samples} samples at a period of {period_s!r} s"
        return None

    def start_paced(self, table_v: NDArray[np.float64], period_s: float) -> SimPlayback:
        refusal = self.pacing_refusal(period_s, len(table_v))
        if refusal is not None:
            raise BoardError(refusal)
        check_table(table_v)
        self._refuse_while_playing("start another paced playback")
        self._call(Hook.WRITE)
        # The scan starts on the plant's time, so its first sample sees the rig as it is.
        self._playback = SimPlayback(self, self._clock, table_v, period_s, self._t_plant)
        return self._playback

    def play_sample(self, at: float, advance_s: float, out: tuple[float, float]) -> Inputs:
        if advance_s > 0 and not (self._motor_volts == (0.0, 0.0) and self._plant.at_rest):
            self._plant.advance(*self._motor_volts, advance_s)
        self._t_plant = at
        self._act(Hook.PLANT, at)
        self._act(Hook.READ, at)
        inputs = self._scan()
        self._act(Hook.WRITE, at)
        self._set_outputs(*out)
        return inputs

    def poll_call(self) -> None:
        self._ensure_open()
        self._act(Hook.CALL)

    def write_zero(self) -> None:
        self._call(Hook.WRITE)
        self._set_outputs(0.0, 0.0)

    def _refuse_while_playing(self, what: str) -> None:
        if self._playback is not None and self._playback.playing:
            raise BoardError(f"cannot {what} while a paced playback plays; stop it first")

    def _scan(self) -> Inputs:
        pots = self._frozen_pots if self._frozen_pots is not None else self._pot_volts()
        adc = self._adc.convert
        return (adc(self._ao[0]), adc(pots[0]), adc(self._ao[1]), adc(pots[1]))

    def _set_outputs(self, ao0_v: float, ao1_v: float) -> None:
        if not (math.isfinite(ao0_v) and math.isfinite(ao1_v)):
            raise BoardError(f"D/A values must be finite volts, got ({ao0_v!r}, {ao1_v!r})")
        self._ao = (self._dac.convert(ao0_v), self._dac.convert(ao1_v))
        self._motor_volts = motor_volts(self._options.plant, self._ao)

    # what the faults do (`faults.Faulted`)

    def fail(self, what: str) -> NoReturn:
        fault = self._options.fault
        assert fault is not None
        raise BoardError(f"simulated fault: {what} (sim:// fault={fault.kind} at={fault.at:g} s)")

    def freeze_pots(self) -> None:
        self._frozen_pots = self._pot_volts()

    def hold_up(self, seconds: float) -> None:
        self._clock.sleep_until(self._clock.now() + seconds)

    def _call(self, hook: Hook) -> None:
        """What every read and write goes through: faults, then the plant catches up."""
        self._ensure_open()
        self._act(Hook.CALL)
        self._follow_clock()
        self._act(hook)

    def _due(self, hook: Hook, at: float | None = None) -> bool:
        """Whether the fault acts at `hook` by board time `at` (None: the clock's now)."""
        fault = self._fault
        return (
            fault is not None
            and fault.hook is hook
            and not (fault.once and self._fault_acted)
            and (self._clock.now() if at is None else at) >= self._fault_at
        )

    def _act(self, hook: Hook, at: float | None = None) -> None:
        """The fault's action, if it acts at `hook` and is due by `at`."""
        if self._fault is not None and self._due(hook, at):
            self._fault_acted = True
            self._fault.act(self)

    def _follow_clock(self) -> None:
        if self._due(Hook.PLANT):
            self._advance_to(self._fault_at)
            self._act(Hook.PLANT)
        self._advance_to(self._clock.now())

    def _advance_to(self, t: float) -> None:
        if self._motor_volts == (0.0, 0.0) and self._plant.at_rest:
            self._t_plant = max(self._t_plant, t)
            return
        period = self._rig.control.period
        periods = round((t - self._t_plant) / period)
        if periods > 0:
            self._plant.advance(*self._motor_volts, periods * period)
            self._t_plant += periods * period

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
