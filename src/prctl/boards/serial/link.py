"""One request at a time over a serial port, each reply awaited by a deadline.

The codec (`protocol.HostSession`) numbers requests and checks replies; this is
the thin I/O shell around it: write the frame, read until the reply is complete or the
deadline passes (taking, at the deadline, what the port already holds), and apply the
protocol's inter-byte rule (a partial frame followed by 2 ms of silence is rescanned,
which frees a reply hidden behind a false sync). After
any failure the link drops the port's input and the decoder's state, so the next
request starts clean; a reply that arrives later still fails it by its sequence number.
Deadlines are on the port's own time (`time.monotonic`), whatever clock the loop runs on.
"""

from __future__ import annotations

import contextlib
import termios
import time
from collections.abc import Callable
from typing import Protocol, TypeVar

from prctl.boards.serial.protocol import (
    INTER_BYTE_TIMEOUT_MS,
    ExchangeReply,
    HelloReply,
    HelloRequest,
    HostSession,
    Pending,
    SetWatchdogReply,
    ZeroReply,
)
from prctl.errors import BoardError, BoardOpenError

STALL_S = INTER_BYTE_TIMEOUT_MS / 1000
#: Opening the port resets an Arduino (DTR); its bootloader runs for 0.5 to 2 s first.
HELLO_ATTEMPT_S = 0.2
HELLO_BUDGET_S = 3.0

#: what a failing port raises: serial.SerialException is an OSError, but pyserial lets
#: termios.error through from some calls (tcflush on a vanished device)
PORT_ERRORS = (OSError, termios.error)

R = TypeVar("R", bound=HelloReply | ExchangeReply | ZeroReply | SetWatchdogReply)


class Port(Protocol):
    """The part of `serial.Serial` the link uses (a test double provides the same)."""

    timeout: float | None

    @property
    def in_waiting(self) -> int: ...

    def read(self, size: int = 1) -> bytes: ...

    def write(self, data: bytes, /) -> int | None: ...

    def reset_input_buffer(self) -> None: ...

    def close(self) -> None: ...


class Link:
    """A port, the host session on it and the deadlines; `name` prefixes every error."""

    def __init__(self, port: Port, name: str, now: Callable[[], float] = time.monotonic) -> None:
        self.port = port
        self.name = name
        self.now = now
        self.session = HostSession()

    def request(self, pending: Pending[R], timeout_s: float) -> R:
        """Send a started request (`self.session.start(...)`) and return its reply."""
        try:
            self._write(pending.wire)
            return self._await(pending, timeout_s)
        except BoardError:
            # Best effort: a port too broken to drop its input has failed already.
            with contextlib.suppress(BoardError):
                self.resync()
            raise

    def hello(self) -> HelloReply:
        """HELLO until the device answers, for up to `HELLO_BUDGET_S` (it may be booting)."""
        start = self.now()
        attempts = 0
        while True:
            attempts += 1
            try:
                return self.request(self.session.start(HelloRequest()), HELLO_ATTEMPT_S)
            except BoardError as exc:
                # a microsecond of slack: the waits are summed in floating point
                if self.now() - start + HELLO_ATTEMPT_S > HELLO_BUDGET_S + 1e-6:
                    raise BoardOpenError(
                        f"{self.name}: no valid HELLO reply in {HELLO_BUDGET_S:g} s "
                        f"({attempts} attempts; the last: {exc}): is it a prctl serial bridge "
                        "(hal/serial-bridge/firmware) at the URL's baud rate?"
                    ) from exc

    def round_trips(self, probes: int) -> list[float]:
        """The seconds each of `probes` HELLOs took to be answered (the device is up)."""
        times = []
        for _ in range(probes):
            start = self.now()
            self.request(self.session.start(HelloRequest()), HELLO_ATTEMPT_S)
            times.append(self.now() - start)
        return times

    def resync(self) -> None:
        """Forget whatever was received: the next request starts on a clean stream."""
        try:
            self.port.reset_input_buffer()
        except PORT_ERRORS as exc:
            raise BoardError(f"{self.name}: dropping the input: {exc}") from exc
        finally:
            self.session.resync()

    def close(self) -> None:
        self.port.close()

    def named(self, error: BoardError) -> BoardError:
        """`error`, of the same class, with this link's name in front."""
        return type(error)(f"{self.name}: {error}", code=error.code)

    def _write(self, data: bytes) -> None:
        try:
            self.port.write(data)
        except PORT_ERRORS as exc:
            raise BoardError(f"{self.name}: writing: {exc}; is it still plugged in?") from exc

    def _read(self, timeout_s: float) -> bytes:
        port = self.port
        try:
            if port.timeout != timeout_s:
                port.timeout = timeout_s
            return port.read(max(port.in_waiting, 1))
        except PORT_ERRORS as exc:
            raise BoardError(f"{self.name}: reading: {exc}; is it still plugged in?") from exc

    def _waiting(self) -> bytes:
        """What the port has received and not yet handed over, read without waiting."""
        port = self.port
        try:
            size = port.in_waiting
            return port.read(size) if size else b""
        except PORT_ERRORS as exc:
            raise BoardError(f"{self.name}: reading: {exc}; is it still plugged in?") from exc

    def _await(self, pending: Pending[R], timeout_s: float) -> R:
        deadline = self.now() + timeout_s
        decoder = self.session.decoder
        while True:
            remaining = deadline - self.now()
            data = self._read(min(remaining, STALL_S)) if remaining > 0 else b""
            try:
                if remaining <= 0:
                    # A reply the port already holds counts: the host, not the device, was
                    # late when a busy machine kept it from reading before the deadline.
                    waiting = self._waiting()
                    reply = (pending.feed(waiting) if waiting else None) or pending.stall()
                    if reply is None:
                        raise pending.timed_out(timeout_s - remaining)
                elif data:
                    reply = pending.feed(data)
                elif decoder.pending:
                    reply = pending.stall()  # silence after a partial frame: rule 5
                else:
                    reply = None
            except BoardError as exc:
                raise self.named(exc) from exc
            if reply is not None:
                return reply
