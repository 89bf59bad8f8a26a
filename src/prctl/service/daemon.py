"""`prctl serve` from start to stop: two processes, the loop's and the API's.

The process started (systemd's main PID) forks the API process
(`prctl.service.api_process`) before any thread exists, then opens and zeroes the
board, binds or takes the socket, hands it to the API process and runs the
controller: the loop process holds nothing but the control
thread, a thread reading the channel (a few messages per move) and its main thread
waiting for signals. No request reaches its interpreter: connections, JSON, `status`
(from the snapshot the controller publishes) and the record listing are the API
process's. The watchdog pings come from the control thread (`prctl.service.watchdog`)
of the main PID (`NotifyAccess=main`), so they prove the loop alive.

systemd is told `READY=1` once the board is open, its outputs zeroed and the API
process told to serve; `STOPPING=1` when a stop signal arrives: SIGTERM, SIGINT,
SIGHUP, SIGQUIT, SIGUSR1, SIGUSR2, SIGALRM or SIGPIPE, each of which stops the service
as SIGTERM does. Stopping aborts a running move at its next tick (its record kept, its
outputs zeroed), ends the control thread, hangs up the API process, closes the board
(which zeroes it once more) and exits 0. If the API process dies, the loop process
stops the same way but exits 1, so that systemd restarts the service.
"""

from __future__ import annotations

import logging
import os
import signal
import socket
import threading
import time
from collections.abc import Callable
from pathlib import Path

from prctl.boards.registry import BoardUrl, open_board
from prctl.clock import MonotonicClock
from prctl.config import RigConfig
from prctl.errors import PrctlError, ServiceError
from prctl.runner.abort import STOP_SIGNALS
from prctl.service.api_process import PUBLISHED_AT, fork_api
from prctl.service.controller import Controller, MoveSettings
from prctl.service.listener import api_listener
from prctl.service.loop_end import LoopEnd
from prctl.service.protocol import encode
from prctl.service.replies import Status
from prctl.service.snapshot import Snapshot
from prctl.service.systemd import Notifier, listen_sockets

log = logging.getLogger("prctl.service")

#: how long stopping waits for the move's exit path; below the unit's TimeoutStopSec
STOP_TIMEOUT_S = 8.0
#: how often the main thread checks that the control thread and the API process live
LIVENESS_S = 0.2
#: how long the API process has to exit once hung up
API_EXIT_S = 2.0


def serve(
    rig: RigConfig,
    url: BoardUrl,
    socket_path: Path,
    settings: MoveSettings,
) -> None:
    """Run the service until a stop signal; raises on a failure to start or stop."""
    # The stop signals are blocked before any thread or process starts (both inherit
    # the mask) and taken by the main thread with sigtimedwait: no handler ever runs
    # inside a lock that the stopping code needs.
    signal.pthread_sigmask(signal.SIG_BLOCK, STOP_SIGNALS)
    notifier = Notifier()
    activated = listen_sockets()
    snapshot = Snapshot()
    pid, sock = fork_api(snapshot, rig, settings, STOP_SIGNALS)
    try:
        _serve_loop(rig, url, settings, notifier, snapshot, sock, (activated, socket_path))
    finally:
        sock.close()
        _reap(pid)


def snapshot_publisher(snapshot: Snapshot) -> Callable[[Status], None]:
    """The controller's `on_status`: the status as the API process will read it."""

    def publish(status: Status) -> None:
        snapshot.publish(encode({**status.to_json(), PUBLISHED_AT: time.monotonic()}))

    return publish


def _serve_loop(
    rig: RigConfig,
    url: BoardUrl,
    settings: MoveSettings,
    notifier: Notifier,
    snapshot: Snapshot,
    sock: socket.socket,
    listen: tuple[list[socket.socket], Path],
) -> None:
    """Open the board, hand the API process the socket, run until told to stop."""
    clock = MonotonicClock()
    try:
        board = open_board(url, rig, clock)
    except PrctlError as exc:
        notifier.status(f"failed: {exc}")
        raise
    publish = snapshot_publisher(snapshot)
    controller = Controller(rig, board, clock, notifier, settings, on_status=publish)
    end = LoopEnd(sock, controller)
    failure: ServiceError | None = None
    try:
        board.zero()
        with api_listener(*listen) as listener:
            end.start()
            controller.start(helpers=(threading.get_native_id(), end.native_id))
            reason = "the service is stopping"
            try:
                end.ready(listener)
                notifier.ready(f"idle: board {url.text} open, outputs zeroed")
                log.info("serving rig %s on board %s", rig.name, board.info.describe())
                why, failure = _wait_for_stop(controller, end)
                reason = f"{why}: the service is stopping"
                log.info("%s", reason)
                notifier.stopping(
                    f"stopping ({why.removesuffix(' received')}): "
                    "aborting any move, zeroing the outputs"
                )
            finally:
                # The move first (the API shows its outcome meanwhile), the API last.
                controller.stop(reason, STOP_TIMEOUT_S)
                end.close()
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
    if failure is not None:
        raise failure


def _wait_for_stop(controller: Controller, end: LoopEnd) -> tuple[str, ServiceError | None]:
    """Why the service stops, and the error to exit with (None for a signal)."""
    while True:
        info = signal.sigtimedwait(STOP_SIGNALS, LIVENESS_S)
        if info is not None:
            return f"{signal.Signals(info.si_signo).name} received", None
        if not controller.alive:
            raise ServiceError("the control thread ended unexpectedly")
        if not end.alive:
            why = "the API process ended"
            return why, ServiceError(f"{why} unexpectedly; the move, if any, was aborted")


def _reap(pid: int) -> None:
    """Wait for the API process to exit (it does once hung up); kill it if it does not."""
    deadline = time.monotonic() + API_EXIT_S
    while time.monotonic() < deadline:
        done, _ = os.waitpid(pid, os.WNOHANG)
        if done:
            return
        time.sleep(0.02)
    log.error("the API process did not exit in %g s; killing it", API_EXIT_S)
    os.kill(pid, signal.SIGKILL)
    os.waitpid(pid, 0)
