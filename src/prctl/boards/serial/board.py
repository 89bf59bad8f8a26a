"""A microcontroller DAQ on USB serial (`serial://`; hal/serial-bridge/PROTOCOL.md).

Opening: the port (pyserial, imported here only), HELLO (retried while an Arduino boots
after the port's DTR reset), a check that the bridge fits the rig (`fit`),
SET_WATCHDOG, then ZERO, so the outputs start at 0 V whatever an earlier host left.

Each `read_inputs` and each `write_outputs` is one EXCHANGE (inputs sampled as it
arrives, then its outputs applied). A read re-sends the codes of the last write and
returns the inputs, so they are those of the moment of the call, as on every other
backend, and the loop-back channels (0 and 2) show the previous tick's outputs, settled;
a write sends the new codes and drops the inputs. Why two exchanges a tick, and the
figures behind the timeouts: docs/design.md §10.

Each reply is awaited for the reply timeout: the URL's `timeout=`, else one measured at
open (`measured_timeout`); both are in the record (`board_info`). A later reply is
ridden out: the request (EXCHANGE and ZERO are idempotent) is sent again, waiting twice
as long each time, for up to the rig's `control.max_gap` less a period (`reply_waits`),
each retry dropping the late replies to the attempts before it by their sequence
numbers. A corrupted or dropped byte is a late reply too. Each request sent again is
counted (`counts.late_replies`, in meta.json's `board_counts`).

Every other failure is a board fault: no reply to the last attempt (`BoardTimeoutError`,
counting the discarded bytes and the attempts), a wrong sequence number, an ERROR reply,
a reply flag saying the device clamped a code or its watchdog zeroed outputs the host
had driven (`BoardError`). Before raising, the backend drops its input and tries ZERO;
the message says whether that worked. A watchdog trip while the outputs were already at
0 V changed nothing and is only counted (`counts.idle_trips`): every EXCHANGE arms the
watchdog, so it trips whenever the host idles between the start-pose reads and the move
(the operator's confirmation).
"""

from __future__ import annotations

import contextlib
import errno
from dataclasses import asdict, dataclass, replace
from typing import TYPE_CHECKING

from prctl.boards.backend import Capabilities
from prctl.boards.base import (
    BoardBase,
    BoardInfo,
    Inputs,
    after_zeroing,
    clamp_outputs,
    zero_with_retries,
)
from prctl.boards.hints import UDEV_HINT
from prctl.boards.serial.fit import check_fit
from prctl.boards.serial.link import HELLO_ATTEMPT_S, STALL_S, Link, Port, R
from prctl.boards.serial.options import SerialOptions, parse_serial_options
from prctl.boards.serial.protocol import (
    LATE_WINDOW,
    ExchangeRequest,
    HelloReply,
    Request,
    SetWatchdogRequest,
    Status,
    ZeroRequest,
)
from prctl.errors import BoardError, BoardOpenError, BoardTimeoutError

if TYPE_CHECKING:
    from prctl.boards.registry import BoardUrl
    from prctl.clock import Clock
    from prctl.config import RigConfig

#: real hardware: the loop paces the ticks in real time, the device answers at its own
CAPABILITIES = Capabilities()

#: HELLOs timed at open, after the one that found the device, to set the reply timeout
ROUND_TRIP_PROBES = 5
#: the measured timeout: this many times the slowest probe's round trip ...
TIMEOUT_PER_ROUND_TRIP = 4
#: ... at least this (a reply survives a scheduling hiccup however fast the link) ...
MIN_TIMEOUT_S = 0.002
#: ... and at most this fraction of the period (two replies per tick, and the rest)
MAX_TIMEOUT_PERIODS = 0.4

#: ZERO attempts after a fault: a reply to the failed request may still be on its way
#: and fail the first one by its sequence number.
ZERO_ATTEMPTS = 2


@dataclass
class LinkCounts:
    """What the link survived without failing (for diagnostics)."""

    #: replies flagging that the device discarded received bytes (a noisy line)
    rx_discarded: int = 0
    #: watchdog trips while the outputs were at 0 V (the host idled)
    idle_trips: int = 0
    #: EXCHANGEs and ZEROs sent again because the reply to the one before was late or broken
    late_replies: int = 0


def open_board(url: BoardUrl, rig: RigConfig, clock: Clock) -> SerialBridgeBoard:
    """Open, check and zero the bridge `url` names."""
    del clock  # replies are awaited on the port's time; the loop paces the ticks
    options = parse_serial_options(url, rig)
    port = open_port(options, url.text)
    try:
        return connect(Link(port, url.text), rig, options)
    except BaseException:
        port.close()
        raise


def open_port(options: SerialOptions, name: str) -> Port:
    import serial

    try:
        port: Port = serial.serial_for_url(
            options.device,
            baudrate=options.baud,
            timeout=STALL_S,
            write_timeout=HELLO_ATTEMPT_S if options.timeout_s is None else options.timeout_s,
            exclusive=True,
        )
    except (OSError, ValueError) as exc:
        raise BoardOpenError(f"{name}: {_open_problem(options.device, exc)}") from exc
    return port


def _open_problem(device: str, exc: OSError | ValueError) -> str:
    code = getattr(exc, "errno", None)
    if code in (errno.ENOENT, errno.ENODEV, errno.ENXIO):
        return f"no device {device}: plug the bridge in, or pick a port `prctl boards` lists"
    if code in (errno.EACCES, errno.EPERM):
        return f"no permission to open {device}: {UDEV_HINT}"
    if code in (errno.EAGAIN, errno.EBUSY):
        return (
            f"{device} is held by another program (the prctl service? systemctl stop "
            "'prctl@*'; a serial monitor?)"
        )
    return f"cannot open {device} as a serial port: {exc}"


def connect(link: Link, rig: RigConfig, options: SerialOptions) -> SerialBridgeBoard:
    """HELLO, fit check, SET_WATCHDOG and ZERO on an open link; `BoardOpenError` if not."""
    try:
        hello = link.hello()
        check_fit(hello, rig, link.name)
        round_trip = None
        timeout = options.timeout_s
        if timeout is None:
            timeout, round_trip = measured_timeout(link, rig.control.period)
        set_to = link.request(link.session.start(SetWatchdogRequest(options.watchdog_ms)), timeout)
        if set_to.timeout_ms != options.watchdog_ms:
            raise BoardError(
                f"{link.name}: asked for a {options.watchdog_ms} ms watchdog, the device "
                f"set {set_to.timeout_ms} ms"
            )
        board = SerialBridgeBoard(link, hello, rig, options, timeout, round_trip)
        board.zero()
    except BoardOpenError:
        raise
    except BoardError as exc:
        raise BoardOpenError(f"{exc} (while opening; nothing moved)", code=exc.code) from exc
    return board


def reply_waits(timeout_s: float, period_s: float, max_gap_s: float) -> tuple[float, ...]:
    """How long each attempt at one EXCHANGE or ZERO waits for its reply (see the docstring).

    The timeout, the timeout again, then doubling, until they add up to `max_gap_s` less
    one period; no more attempts than a retry's late-reply window reaches back over. A
    timeout as long as that budget is one attempt.
    """
    budget = max_gap_s - period_s
    waits = [timeout_s]
    while sum(waits) < budget - 1e-9 and len(waits) <= LATE_WINDOW:
        grown = waits[-1] * (2 if len(waits) > 1 else 1)
        waits.append(min(grown, budget - sum(waits)))
    return tuple(waits)


def measured_timeout(link: Link, period: float) -> tuple[float, float]:
    """The reply timeout the link's round trip calls for, and that round trip (s).

    A link whose fastest round trip leaves no room for two in a period cannot keep it:
    refused (`BoardOpenError`), unless a `timeout=` accepts the overruns.
    """
    trips = link.round_trips(ROUND_TRIP_PROBES)
    high = MAX_TIMEOUT_PERIODS * period
    if min(trips) > high:
        raise BoardOpenError(
            f"{link.name}: the link's round trip is {min(trips) * 1e3:.2f} ms at best, more "
            f"than the {high * 1e3:g} ms a {period * 1e3:g} ms period allows each of a "
            "tick's two exchanges; use a faster baud rate or a longer control.period, or "
            "give timeout= to accept late ticks"
        )
    slowest = max(trips)
    return min(high, max(MIN_TIMEOUT_S, TIMEOUT_PER_ROUND_TRIP * slowest)), slowest


class SerialBridgeBoard(BoardBase):
    """A serial bridge serving one rig; made by `open_board` (see the module's docstring)."""

    def __init__(
        self,
        link: Link,
        hello: HelloReply,
        rig: RigConfig,
        options: SerialOptions,
        timeout_s: float,
        round_trip_s: float | None,
    ) -> None:
        self._link = link
        self._hello = hello
        #: how long each attempt at one EXCHANGE or ZERO waits (`reply_waits`)
        self.reply_waits = reply_waits(timeout_s, rig.control.period, rig.control.max_gap)
        self._ai = rig.daq.channels.ai
        self._ao = rig.daq.channels.ao
        self._ao_limits = rig.daq.ao_range
        self._zero_codes = (hello.ao_zero_code,) * hello.ao_channels
        #: what the device puts out, as far as the host knows
        self._codes = self._zero_codes
        self.counts = LinkCounts()
        self._info = BoardInfo(
            backend="serial",
            product=hello.device_id,
            serial=options.device,
            ai_channels=len(self._ai),
            ao_channels=len(self._ao),
            ai_range_v=hello.ai_range_v,
            ao_range_v=hello.ao_range_v,
            ai_bits=hello.ai_bits,
            ao_bits=hello.ao_bits,
            reply_timeout_s=timeout_s,
            round_trip_s=round_trip_s,
        )

    @property
    def info(self) -> BoardInfo:
        return self._info

    @property
    def hello(self) -> HelloReply:
        return self._hello

    def read_inputs(self) -> Inputs:
        self._ensure_open()
        volts = self._exchange(self._codes)
        v0, v1, v2, v3 = (volts[ch] for ch in self._ai)
        return (v0, v1, v2, v3)

    def write_outputs(self, ao0_v: float, ao1_v: float) -> None:
        self._ensure_open()
        try:
            volts = clamp_outputs(ao0_v, ao1_v, self._ao_limits)
        except BoardError as exc:
            raise self._fault(exc) from None
        channel_volts = [0.0] * self._hello.ao_channels
        for channel, value in zip(self._ao, volts, strict=True):
            channel_volts[channel] = value
        codes = self._hello.ao_codes(channel_volts)
        self._exchange(codes)
        self._codes = codes

    def zero(self) -> None:
        """ZERO; a watchdog trip it reports is counted (the outputs are at 0 V either way)."""
        self._ensure_open()
        error = self._try_zero()
        if error is not None:
            raise type(error)(f"zeroing the outputs failed: {error}", code=error.code)

    def _try_zero(self) -> BoardError | None:
        """None once a ZERO was acknowledged, else the last attempt's error."""
        return zero_with_retries(self._zero_once, ZERO_ATTEMPTS, BoardError)

    def _zero_once(self) -> None:
        # the replies a fault abandoned may still arrive: not a reason to fail
        reply = self._ask(ZeroRequest(), recovering=True)
        self._codes = self._zero_codes
        self._count(reply.status)

    def _exchange(self, codes: tuple[int, ...]) -> tuple[float, ...]:
        """One EXCHANGE: the volts on every A/D channel of the device, sampled as it arrived."""
        try:
            reply = self._ask(ExchangeRequest(codes))
        except BoardError as exc:
            raise self._zeroed(exc) from exc
        status = self._count(reply.status)
        if Status.WATCHDOG_TRIPPED in status and self._codes == self._zero_codes:
            self.counts.idle_trips += 1
            status &= ~Status.WATCHDOG_TRIPPED
        try:
            replace(reply, status=status).raise_for_status()
            return self._hello.ai_volts(reply.ai_codes)
        except BoardError as exc:
            raise self._fault(exc) from exc

    def _ask(self, request: Request[R], *, recovering: bool = False) -> R:
        """The reply to an idempotent `request`, sent again while replies come late.

        `recovering`: drop late replies from the first attempt on (after a fault).
        """
        link = self._link
        *retried, last = self.reply_waits
        for attempt, wait in enumerate(retried):
            with contextlib.suppress(BoardTimeoutError):
                pending = link.session.start(request, skip_late=recovering or attempt > 0)
                return link.request(pending, wait)
            self.counts.late_replies += 1
        try:
            final = link.session.start(request, skip_late=recovering or bool(retried))
            return link.request(final, last)
        except BoardTimeoutError as exc:
            if not retried:
                raise
            waited, first = sum(self.reply_waits) * 1e3, retried[0] * 1e3
            raise BoardTimeoutError(
                f"{exc}; the last of {len(self.reply_waits)} attempts, {waited:.1f} ms in "
                f"all, the first given the {first:.1f} ms reply timeout",
                code=exc.code,
            ) from exc

    def link_counts(self) -> dict[str, int]:
        return asdict(self.counts)

    def _count(self, status: Status) -> Status:
        if Status.RX_DISCARDED in status:
            self.counts.rx_discarded += 1
        return status

    def _fault(self, error: BoardError) -> BoardError:
        """A fault found here rather than by the link: named, and raised zeroed."""
        return self._zeroed(self._link.named(error))

    def _zeroed(self, error: BoardError) -> BoardError:
        """`error` once the input was dropped and ZERO tried, saying whether it worked."""
        with contextlib.suppress(BoardError):  # a port that cannot drop input fails ZERO too
            self._link.resync()
        failed = self._try_zero()
        return after_zeroing(error, None if failed is None else str(failed))

    def _release(self) -> None:
        self._link.close()
