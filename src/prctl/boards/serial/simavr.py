"""The serial bridge's real firmware on a simulated ATmega328P, the simulated rig behind it.

`hal/serial-bridge/simavr/` builds `serial-bridge-sim`, which runs the firmware's ELF
under simavr with the UART on a pty; this module starts it and is its analog side. At
power-on, at every /LDAC latch of new codes and every control period of the AVR's
simulated clock the program asks
for the four A/D pins' voltages, naming the MCP4922's latched codes; the answer comes
from a `sim://` board (`SimBoard`) on a virtual clock set to that simulated time, wired
as hal/serial-bridge/firmware/WIRING.md wires the rig: the D/A codes through the output
stage (code k is -5 V + k·10 V/4096) into the amplifier and plant, the loop-back and pot
volts through the input networks (0.4·v + 2.048 V at the pin). So the firmware closes
the loop with the same physics as `sim://`, on its own clock.

The simulated board's converters are set to the bridge's (a 10-bit A/D over ±5.12 V, a
12-bit D/A over ±5 V) whatever the rig config says, since they are the AVR's and the
MCP4922's here; the rig must still say `daq.ai_bits = 10` for the host to accept the
bridge (`fit`).

The program logs every latched D/A word with its simulated time (`latched()`), and with
`trace=True` every UART byte (`uart()`), which is how the tests read the firmware's
timing in cycles.
"""

from __future__ import annotations

import contextlib
import select
import signal
import subprocess
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import IO, Self

from prctl.boards.registry import parse_board_url
from prctl.boards.sim import board as sim
from prctl.clock import VirtualClock
from prctl.config import RigConfig
from prctl.errors import BoardOpenError, BoardUrlError

#: the simulated ATmega328P's clock, Hz
F_CPU = 16_000_000
#: the MCP4922 behind its output stage (WIRING.md): code k is DAC_LOW + k·DAC_LSB
DAC_BITS = 12
DAC_LOW = -5.0
DAC_LSB = 10.0 / (1 << DAC_BITS)
#: the input networks (WIRING.md): ±5.12 V onto the ADC's 0..4.096 V
AI_RANGE = (-5.12, 5.12)
AI_BITS = 10
PIN_GAIN = 0.4
PIN_OFFSET_V = 2.048
#: how long the program may take to build its AVR and print its pty
START_S = 30.0
STOP_S = 10.0


@dataclass(frozen=True, slots=True)
class Latch:
    """One /LDAC latch: the simulated time and both channels' codes."""

    t_s: float
    codes: tuple[int, int]

    @property
    def volts(self) -> tuple[float, float]:
        return (dac_volts(self.codes[0]), dac_volts(self.codes[1]))


@dataclass(frozen=True, slots=True)
class UartByte:
    """A byte on the UART: `rx` from its start bit, `tx` to the end of its stop bit."""

    t_s: float
    direction: str
    value: int


@dataclass(frozen=True, slots=True)
class RoundTrip:
    """A request's bytes and the reply's on the UART (both with `trace=True`)."""

    request: list[UartByte]
    reply: list[UartByte]

    @property
    def span_s(self) -> float:
        """From the request's first start bit to the reply's last stop bit."""
        return self.reply[-1].t_s - self.request[0].t_s


def round_trips(uart: list[UartByte]) -> list[RoundTrip]:
    """The UART's bytes cut into requests and their replies (one outstanding at a time)."""
    trips: list[RoundTrip] = []
    for byte in uart:
        if byte.direction == "rx" and (not trips or trips[-1].reply):
            trips.append(RoundTrip([], []))
        if trips:
            (trips[-1].request if byte.direction == "rx" else trips[-1].reply).append(byte)
    return trips


def dac_volts(code: int) -> float:
    return DAC_LOW + code * DAC_LSB


def pin_microvolts(volts: float) -> int:
    return round((PIN_GAIN * volts + PIN_OFFSET_V) * 1e6)


def bridge_rig(rig: RigConfig) -> RigConfig:
    """`rig` with the bridge's converters, for the simulated board behind it."""
    daq = rig.daq.model_copy(
        update={"ai_range": AI_RANGE, "ai_bits": AI_BITS, "ao_range": (-5.0, 5.0)}
    )
    return rig.model_copy(update={"daq": daq.model_copy(update={"ao_bits": DAC_BITS})})


class SimulatedBridge:
    """`serial-bridge-sim` running `firmware`; `path` is its pty (`serial://` + path).

    Starts on construction and stops on `stop()` (SIGTERM) or leaving the `with` block;
    it also ends by itself if this process goes away (its stdin closes).
    """

    def __init__(
        self,
        rig: RigConfig,
        program: Path,
        firmware: Path,
        log: Path,
        sim_url: str = "sim://",
        trace: bool = False,
    ) -> None:
        url = parse_board_url(sim_url)
        if url.scheme != "sim" or "fault" in url.options:
            raise BoardUrlError(
                f"the simulated bridge's analog side is a sim:// board without faults, "
                f"not {sim_url!r}"
            )
        self._rig = rig
        self._clock = VirtualClock(0.0)
        self._board = sim.open_board(url, bridge_rig(rig), self._clock)
        self._written = (-1, -1)
        self.log = log
        period_us = round(rig.control.period * 1e6)
        command = [str(program), "--period-us", str(period_us)]
        command += ["--trace"] if trace else []
        self._process = subprocess.Popen(
            [*command, str(firmware), str(log)],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
            bufsize=1,
        )
        assert self._process.stdin is not None and self._process.stdout is not None
        self._to: IO[str] = self._process.stdin
        self._from: IO[str] = self._process.stdout
        try:
            self.path = self._read_pty()
        except BaseException:
            self._kill()
            raise
        self._stopped = False
        self._thread = threading.Thread(target=self._serve, name="simavr-plant", daemon=True)
        self._thread.start()

    def _read_pty(self) -> str:
        """Answers the plant's requests of the boot until the program names its pty."""
        deadline = time.monotonic() + START_S
        while True:
            ready, _, _ = select.select([self._from], [], [], deadline - time.monotonic())
            line = self._from.readline() if ready else ""
            if not line.startswith("p "):
                break
            self._reply(line)
        if not line.startswith("pty /dev/"):
            raise BoardOpenError(
                f"the simulated bridge did not start (exit {self._process.poll()}): {line!r}"
            )
        return line.split(" ", 1)[1].strip()

    def _serve(self) -> None:
        try:
            for line in self._from:
                self._reply(line)
        except (BrokenPipeError, ValueError):
            pass  # stopped while answering: the program is gone

    def _reply(self, line: str) -> None:
        tag, t_us, a, b = line.split()
        assert tag == "p", line
        self._to.write(self._answer(float(t_us) * 1e-6, (int(a), int(b))))
        self._to.flush()

    def _answer(self, t_s: float, codes: tuple[int, int]) -> str:
        self._clock.sleep_until(t_s)
        if codes != self._written:
            channels = self._rig.daq.channels.ao
            self._board.write_outputs(dac_volts(codes[channels[0]]), dac_volts(codes[channels[1]]))
            self._written = codes
        pins = [pin_microvolts(0.0)] * 4
        for channel, volts in zip(
            self._rig.daq.channels.ai, self._board.read_inputs(), strict=True
        ):
            pins[channel] = pin_microvolts(volts)
        return " ".join(str(uv) for uv in pins) + "\n"

    def latched(self) -> list[Latch]:
        """Every D/A word latched so far, the power-on state first."""
        out = [Latch(0.0, (0, 0))]
        for words in self._log_lines("dac"):
            out.append(Latch(float(words[0]) * 1e-6, (int(words[2]), int(words[3]))))
        return out

    def uart(self) -> list[UartByte]:
        """Every UART byte so far (with `trace=True`)."""
        return [
            UartByte(float(w[0]) * 1e-6, w[1], int(w[2], 16)) for w in self._log_lines("rx", "tx")
        ]

    def marks(self) -> list[tuple[int, int]]:
        """(value, cycle) of each GPIOR0 write: a benchmark build's marks."""
        return [(int(w[2]), int(w[3])) for w in self._log_lines("mark")]

    def overruns(self) -> int:
        """Received bytes the real UART would have lost (its 2-byte buffer full)."""
        return len(self._log_lines("overrun"))

    @property
    def outputs(self) -> tuple[float, float]:
        """The volts on the theta and xoa D/A outputs now (the last latched word)."""
        codes = self.latched()[-1].codes
        channels = self._rig.daq.channels.ao
        return (dac_volts(codes[channels[0]]), dac_volts(codes[channels[1]]))

    def _log_lines(self, *tags: str) -> list[list[str]]:
        lines = self.log.read_text().splitlines()
        return [w for w in (line.split() for line in lines) if len(w) > 1 and w[1] in tags]

    def wait(self) -> int:
        """Until the program ends by itself; its exit code."""
        return self._process.wait()

    def stop(self) -> int:
        """SIGTERM, and its exit code (0: it stopped cleanly)."""
        if not self._stopped:
            self._stopped = True
            if self._process.poll() is None:
                self._process.send_signal(signal.SIGTERM)
            try:
                self._process.wait(timeout=STOP_S)
            except subprocess.TimeoutExpired:
                self._kill()
            self._thread.join(timeout=STOP_S)
            self._close_pipes()
            self._board.close()
        return self._process.returncode

    def _kill(self) -> None:
        self._process.kill()
        self._process.wait()
        self._close_pipes()

    def _close_pipes(self) -> None:
        for pipe in (self._to, self._from):
            with contextlib.suppress(BrokenPipeError, OSError):
                pipe.close()

    def __enter__(self) -> Self:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.stop()
