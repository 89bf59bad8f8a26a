"""A serial-bridge device in Python on a pseudo-terminal, its analog side the simulated rig.

It answers hal/serial-bridge/PROTOCOL.md as the firmware's `device.c` does (clamping,
latched status flags, the output watchdog, one BAD_CRC per burst), so that
`serial:///dev/pts/N` can be opened like a real bridge: by the tests, and by hand with
`scripts/serial_emulator.py`. Behind its converters sits a `sim://` board (`SimBoard`)
for the rig, so the D/A, amplifier, plant, potentiometer and A/D path is the
simulator's own. The device's converters are 2**n-step ones like the MCP4922's and the
simulator's (code k is low + k·span/2**n), so a code crosses into the simulator
unchanged; the host scales by the protocol's nominal mapping (code 2**n - 1 is the
range's top), which reads up to one LSB high, as on the real bridge.

Time. The plant and the watchdog follow the `clock` the emulator is given: at each
request the simulated board is brought to `clock.now()`. In a test that runs the host
in the same process, that is the host's own clock (a `VirtualClock` runs a move as fast
as it goes, and a silence on it trips the watchdog as a real one would). Across
processes the only shared time line is the real one (`MonotonicClock`): the host's
loop paces itself on it, and the plant follows it. A watchdog trip is applied at the
instant it fell due (the plant runs on with the old outputs until then, and with 0 V
after), found when the next request arrives or the line goes idle.
"""

from __future__ import annotations

import os
import select
import threading
import tty
from dataclasses import replace
from types import TracebackType
from typing import Any, Self

from prctl.boards.registry import parse_board_url
from prctl.boards.serial.protocol import (
    DEFAULT_WATCHDOG_MS,
    INTER_BYTE_TIMEOUT_MS,
    MAX_DEVICE_ID,
    PROTOCOL_VERSION,
    DeviceSession,
    ErrorCode,
    ErrorReply,
    ExchangeReply,
    ExchangeRequest,
    HelloReply,
    HelloRequest,
    Incoming,
    Reply,
    Request,
    SetWatchdogReply,
    SetWatchdogRequest,
    Status,
    ZeroReply,
    ZeroRequest,
    encode_reply,
)
from prctl.boards.sim import board as sim
from prctl.boards.sim.options import without_faults
from prctl.clock import Clock, VirtualClock
from prctl.config import RigConfig
from prctl.errors import BoardUrlError
from prctl.plant import Plant
from prctl.plant.electronics import Converter

STALL_S = INTER_BYTE_TIMEOUT_MS / 1000
#: how often an idle emulator looks at its watchdog
IDLE_POLL_S = 0.05


def rig_hello(rig: RigConfig, watchdog_ms: int = DEFAULT_WATCHDOG_MS) -> HelloReply:
    """A HELLO reply describing the rig's own converters (the simulator's)."""
    daq = rig.daq
    return HelloReply(
        version=PROTOCOL_VERSION,
        ai_channels=max(daq.channels.ai) + 1,
        ao_channels=max(daq.channels.ao) + 1,
        ai_bits=daq.ai_bits,
        ao_bits=daq.ao_bits,
        ai_range_mv=(round(daq.ai_range[0] * 1e3), round(daq.ai_range[1] * 1e3)),
        ao_range_mv=(round(daq.ao_range[0] * 1e3), round(daq.ao_range[1] * 1e3)),
        watchdog_ms=watchdog_ms,
        device_id=f"prctl-emulator/1 {rig.name}"[:MAX_DEVICE_ID],
    )


class SerialEmulator:
    """The device on a pty; `path` is the name to open (`serial://` + path).

    `start()` serves in a daemon thread, `serve()` in the calling one; `stop()` (or
    leaving the `with` block) ends it. `sim_url` configures the simulated board behind
    the converters (plant overlay, start pose, noise, seed), without faults: a faulty
    line is the tests' to make.
    """

    def __init__(self, rig: RigConfig, clock: Clock, sim_url: str = "sim://") -> None:
        url = parse_board_url(sim_url)
        if not without_faults(url):
            raise BoardUrlError(
                f"the emulator's analog side is a sim:// board without faults, not {sim_url!r}"
            )
        self._clock = clock
        self._device_clock = VirtualClock(clock.now())
        self._t0 = clock.now()
        self._rig = rig
        self._board = sim.open_board(url, rig, self._device_clock)
        self._dac = Converter(*rig.daq.ao_range, rig.daq.ao_bits)
        self._adc = Converter(*rig.daq.ai_range, rig.daq.ai_bits)
        self.hello = rig_hello(rig)
        self._session = DeviceSession(ao_channels=self.hello.ao_channels)
        self._watchdog_ms = self.hello.watchdog_ms
        self._armed = False
        self._latched = Status(0)
        self._last_accept = self._t0
        self._outputs = (0.0, 0.0)
        #: requests answered, by type name (the tests read it)
        self.answered: dict[str, int] = {}
        self._master, self._slave = os.openpty()
        tty.setraw(self._slave)  # no echo or line editing before the host opens it
        self.path = os.ttyname(self._slave)
        self._wake_r, self._wake_w = os.pipe()
        self._thread: threading.Thread | None = None
        self._stopped = False

    @property
    def plant(self) -> Plant:
        return self._board.plant

    @property
    def outputs(self) -> tuple[float, float]:
        """The volts on the theta and xoa D/A outputs now."""
        return self._outputs

    def start(self) -> Self:
        self._thread = threading.Thread(target=self.serve, name="serial-emulator", daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        if self._stopped:
            return
        self._stopped = True
        os.write(self._wake_w, b"x")
        if self._thread is not None:
            self._thread.join()
        for fd in (self._master, self._slave, self._wake_r, self._wake_w):
            os.close(fd)
        self._board.close()

    def __enter__(self) -> Self:
        return self.start()

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.stop()

    def inject(self, data: bytes) -> None:
        """Put bytes on the line to the host (garbage, a forged frame)."""
        os.write(self._master, data)

    def serve(self) -> None:
        """Answer requests until `stop()`."""
        while True:
            wait = STALL_S if self._session.decoder.pending else IDLE_POLL_S
            ready, _, _ = select.select([self._master, self._wake_r], [], [], wait)
            if self._wake_r in ready:
                return
            if self._master in ready:
                incoming = self._session.feed(os.read(self._master, 4096))
            elif self._session.decoder.pending:
                incoming = self._session.stall()
            else:
                self._watchdog(self._clock.now())
                continue
            for item in incoming:
                self._answer(item)

    def _answer(self, item: Incoming) -> None:
        now = self._clock.now()
        self._watchdog(now)
        self._device_clock.sleep_until(now)
        message = item.message
        reply: Reply
        if isinstance(message, ErrorReply):
            reply = message  # refused: feeds no watchdog, changes nothing
        else:
            self._last_accept = now
            reply = self.reply_to(message)
        self.answered[type(message).__name__] = self.answered.get(type(message).__name__, 0) + 1
        data = encode_reply(item.seq, reply)
        while data:
            data = data[os.write(self._master, data) :]

    def reply_to(self, message: Request[Any]) -> Reply:
        """What the device answers to an accepted request (and does on receiving it)."""
        if isinstance(message, HelloRequest):
            # A new session: flags from before it would only mislead the new host.
            self._take_status()
            return replace(self.hello, watchdog_ms=self._watchdog_ms)
        if isinstance(message, ExchangeRequest):
            return self._exchange(message.ao_codes)
        if isinstance(message, ZeroRequest):
            self._zero()
            return ZeroReply(self._take_status())
        if isinstance(message, SetWatchdogRequest):
            self._watchdog_ms = message.timeout_ms
            return SetWatchdogReply(message.timeout_ms)
        # registered on the host's side but not taught to this device yet
        return ErrorReply(ErrorCode.UNKNOWN_TYPE, message.TYPE)

    def _exchange(self, codes: tuple[int, ...]) -> ExchangeReply:
        full = (1 << self._dac.bits) - 1
        status = Status.OUTPUT_CLAMPED if max(codes) > full else Status(0)
        clamped = [min(code, full) for code in codes]
        timestamp = round((self._device_clock.now() - self._t0) * 1e6) & 0xFFFFFFFF
        # Sampled before the outputs change, as the firmware does.
        ai_codes = [0] * self.hello.ai_channels
        for channel, volts in zip(
            self._rig.daq.channels.ai, self._board.read_inputs(), strict=True
        ):
            ai_codes[channel] = self._code(self._adc, volts)
        theta, xoa = (
            self._dac.low + clamped[ch] * self._dac.lsb for ch in self._rig.daq.channels.ao
        )
        self._board.write_outputs(theta, xoa)
        self._outputs = (theta, xoa)
        self._armed = True
        return ExchangeReply(tuple(ai_codes), timestamp, status | self._take_status())

    @staticmethod
    def _code(converter: Converter, volts: float) -> int:
        code = round((volts - converter.low) / converter.lsb)
        return min(max(code, 0), (1 << converter.bits) - 1)

    def _zero(self) -> None:
        self._board.zero()
        self._outputs = (0.0, 0.0)
        self._armed = False

    def _take_status(self) -> Status:
        status = self._latched
        if self._session.take_rx_discarded():
            status |= Status.RX_DISCARDED
        self._latched = Status(0)
        return status

    def _watchdog(self, now: float) -> None:
        due = self._last_accept + self._watchdog_ms / 1000
        if self._armed and now > due:
            self._device_clock.sleep_until(due)
            self._zero()
            self._latched |= Status.WATCHDOG_TRIPPED
