"""Asking a running move to stop: from another thread, or from a signal handler.

The loop checks the request once per tick, so a stop always happens at a tick
boundary and the outputs are zeroed by the move's own exit path, never from inside a
signal handler. Every signal whose default action would end the process is caught
during a move: left to its default, a closed terminal (SIGHUP), Ctrl-\\ (SIGQUIT), a
stray `kill -USR1` or an alarm would leave the D/A at its last volts and the record
`running`. (The SIGPIPE a write to a closed stdout raises never gets here: `cli.streams`
takes it back, so only a SIGPIPE someone sent ends the move.)
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from types import FrameType

from prctl.errors import EXIT_ABORTED, EXIT_INTERRUPTED

#: the signals that end a move: SIGINT with exit 130, the others with exit 1
STOP_SIGNALS = (
    signal.SIGINT,
    signal.SIGTERM,
    signal.SIGHUP,
    signal.SIGQUIT,
    signal.SIGUSR1,
    signal.SIGUSR2,
    signal.SIGALRM,
    signal.SIGPIPE,
)


class AbortRequest:
    """A one-shot stop request with the reason and the exit code it implies."""

    def __init__(self) -> None:
        self._event = threading.Event()
        self.reason = ""
        self.exit_code = EXIT_ABORTED

    def request(self, reason: str, exit_code: int = EXIT_ABORTED) -> None:
        """Ask the move to stop; the first request's reason is kept."""
        if not self._event.is_set():
            self.reason = reason
            self.exit_code = exit_code
            self._event.set()

    def is_set(self) -> bool:
        return self._event.is_set()

    def wait(self, timeout: float | None = None) -> bool:
        return self._event.wait(timeout)


@contextmanager
def abort_on_signals(abort: AbortRequest) -> Iterator[None]:
    """Turn each of `STOP_SIGNALS` into an abort request (main thread only): SIGINT's
    exit code is 130, the others' 1."""

    def on_signal(signum: int, _frame: FrameType | None) -> None:
        name = signal.Signals(signum).name
        code = EXIT_INTERRUPTED if signum == signal.SIGINT else EXIT_ABORTED
        abort.request(f"{name} received", code)

    previous = {sig: signal.signal(sig, on_signal) for sig in STOP_SIGNALS}
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
