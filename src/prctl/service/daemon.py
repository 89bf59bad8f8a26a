"""`prctl serve` from start to stop: open and zero the board, serve, stop cleanly.

systemd is told `READY=1` once the board is open, its outputs zeroed and the socket
served; `STOPPING=1` when SIGTERM (or SIGINT, by hand) arrives. Stopping aborts a
running move at its next tick (its record is kept, its outputs zeroed), ends the
control thread, closes the board (which zeroes it once more) and exits 0.
"""

from __future__ import annotations

import logging
import signal
from pathlib import Path

from prctl.boards.registry import BoardUrl, open_board
from prctl.clock import MonotonicClock
from prctl.config import RigConfig
from prctl.errors import PrctlError, ServiceError
from prctl.service.controller import Controller, MoveSettings
from prctl.service.handlers import Handlers
from prctl.service.listener import api_listener
from prctl.service.server import ApiServer
from prctl.service.systemd import Notifier, listen_sockets

log = logging.getLogger("prctl.service")

STOP_SIGNALS = {signal.SIGTERM, signal.SIGINT}
#: how long stopping waits for the move's exit path; below the unit's TimeoutStopSec
STOP_TIMEOUT_S = 8.0


def serve(
    rig: RigConfig,
    url: BoardUrl,
    socket_path: Path,
    settings: MoveSettings,
) -> None:
    """Run the service until SIGTERM or SIGINT; raises on a failure to start or stop."""
    # The stop signals are blocked before any thread starts (threads inherit the mask)
    # and taken by the main thread with sigtimedwait: no handler ever runs inside a
    # lock that the stopping code needs.
    signal.pthread_sigmask(signal.SIG_BLOCK, STOP_SIGNALS)
    notifier = Notifier()
    activated = listen_sockets()
    clock = MonotonicClock()
    try:
        board = open_board(url, rig, clock)
    except PrctlError as exc:
        notifier.status(f"failed: {exc}")
        raise
    controller = Controller(rig, board, clock, notifier, settings)
    try:
        board.zero()
        with api_listener(activated, socket_path) as listener:
            api = ApiServer(listener, Handlers(controller))
            controller.start()
            api.start()
            reason = "the service is stopping"
            try:
                notifier.ready(f"idle: board {url.text} open, outputs zeroed")
                log.info("serving rig %s on board %s", rig.name, board.info.describe())
                why = _wait_for_stop(controller)
                reason = f"{why} received: the service is stopping"
                log.info("%s", reason)
                notifier.stopping(f"stopping ({why}): aborting any move, zeroing the outputs")
            finally:
                # The move first (the API shows its outcome meanwhile), the API last.
                controller.stop(reason, STOP_TIMEOUT_S)
                api.stop()
    finally:
        # A control thread still inside a board call keeps the board: exiting leaves
        # the zeroing to the unit's ExecStopPost (prctl zero).
        if not controller.alive:
            board.close()
    if controller.alive:
        raise ServiceError(
            f"the control thread did not end within {STOP_TIMEOUT_S:g} s of the stop; "
            "the outputs are left to the unit's ExecStopPost (prctl zero)"
        )
    notifier.status("stopped: outputs zeroed")
    log.info("stopped: outputs zeroed")


def _wait_for_stop(controller: Controller) -> str:
    while True:
        info = signal.sigtimedwait(STOP_SIGNALS, 1.0)
        if info is not None:
            return signal.Signals(info.si_signo).name
        if not controller.alive:
            raise ServiceError("the control thread ended unexpectedly")
