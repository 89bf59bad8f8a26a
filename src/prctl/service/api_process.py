"""The service's API process: connections, JSON, status and the record listing.

`prctl serve` forks this process before it opens the board (no thread exists yet, so
the fork copies no lock held mid-call), and hands it the listening socket once the
board is open (`prctl.service.channel`). It serves the socket with `ApiServer` and
`Handlers` as one process would, but its backend is `LoopLink`: `status` reads the
snapshot the loop publishes (`prctl.service.snapshot`), and only a move, a zero or an
abort crosses the channel to the loop process (`prctl.service.channel`), one job and one
abort at a time, the rest refused here as busy. Whatever the clients send, the loop
process sees a few messages per move.

Stop signals are ignored here: the loop process takes them (it is systemd's main PID)
and hangs up the channel once the move is saved, and this process exits when the
channel ends, for whatever reason it ends.
"""

from __future__ import annotations

import contextlib
import itertools
import json
import logging
import os
import signal
import socket
import threading
import time
from collections.abc import Iterable
from typing import Any

from prctl.config import RigConfig
from prctl.errors import ApiErrorCode
from prctl.records.schema import Mode
from prctl.runner import Target
from prctl.service import channel
from prctl.service.answer import Answer
from prctl.service.controller import MoveSettings
from prctl.service.handlers import Handlers
from prctl.service.jobs import ANSWER_TIMEOUT_S
from prctl.service.protocol import RequestError
from prctl.service.replies import Forwarded
from prctl.service.server import ApiServer
from prctl.service.snapshot import Snapshot

log = logging.getLogger("prctl.service")

#: the key of the publication time (time.monotonic(), the same clock in both processes)
PUBLISHED_AT = "published_at"
#: how long an abort waits for the loop process's answer
ABORT_TIMEOUT_S = 5.0


class LoopLink:
    """The loop process as `Handlers` sees a controller."""

    def __init__(
        self, sock: socket.socket, snapshot: Snapshot, rig: RigConfig, settings: MoveSettings
    ) -> None:
        self.rig = rig
        self.settings = settings
        self._sock = sock
        self._snapshot = snapshot
        self._ids = itertools.count(1)
        self._pending: dict[int, Answer[dict[str, Any]]] = {}
        self._lock = threading.Lock()
        self._job = threading.Lock()
        self._abort = threading.Lock()
        #: set with the listening socket once the loop process is ready
        self.ready = threading.Event()
        self.listener: socket.socket | None = None
        self.gone = threading.Event()
        self._reader = threading.Thread(target=self._read, name="prctl-link", daemon=True)
        self._reader.start()

    def status(self) -> Forwarded:
        return Forwarded(self._state())

    def move(self, target: Target, mode: Mode, move_time: float | None, label: str) -> Forwarded:
        request = {
            "op": "move",
            "x_m": target.x_m,
            "y_m": target.y_m,
            "x": target.x_text,
            "y": target.y_text,
            "mode": mode,
            "move_time_s": move_time,
            "label": label,
        }
        return self._job_call(request)

    def zero(self) -> Forwarded:
        return self._job_call({"op": "zero"})

    def abort(self, reason: str) -> Forwarded:
        """Forwarded while a move runs that is not yet aborting (or a job is being
        handed over); answered here otherwise, as the controller would."""
        del reason  # the loop process words it: the API's is the only abort it takes
        with self._abort:
            move = self._state().get("move")
            if move is not None and move["aborting"]:
                return Forwarded({"aborting": True, "run_dir": move["run_dir"]})
            if move is None and not self._job.locked():
                raise RequestError(ApiErrorCode.IDLE, "no move is running; nothing to abort")
            return self._call({"op": "abort"}, ABORT_TIMEOUT_S)

    def _state(self) -> dict[str, Any]:
        status: dict[str, Any] = json.loads(self._snapshot.read())
        age = time.monotonic() - status.pop(PUBLISHED_AT)
        if status["inputs"] is not None:
            status["inputs"]["age_s"] += age
        return status

    def _job_call(self, request: dict[str, Any]) -> Forwarded:
        if not self._job.acquire(blocking=False):
            raise RequestError(
                ApiErrorCode.BUSY, "another move or zero is being handed over; try again"
            )
        try:
            status = self._state()
            # the controller would refuse the same: no message for the loop process
            if status["stopping"]:
                raise RequestError(ApiErrorCode.BUSY, "the service is stopping")
            if status["state"] != "idle":
                what = "the outputs are being zeroed"
                if status.get("move") is not None:
                    running = status["move"]["run_dir"] or "measuring the start pose"
                    what = f"a move is running ({running})"
                raise RequestError(ApiErrorCode.BUSY, f"{what}; wait for it to end, or abort it")
            return self._call(request, ANSWER_TIMEOUT_S)
        finally:
            self._job.release()

    def _call(self, request: dict[str, Any], timeout: float) -> Forwarded:
        ident = next(self._ids)
        answer: Answer[dict[str, Any]] = Answer()
        with self._lock:
            if self.gone.is_set():
                raise RequestError(ApiErrorCode.FAILED, "the loop process is gone")
            self._pending[ident] = answer
        try:
            channel.send(self._sock, {**request, "id": ident})
            try:
                return Forwarded(answer.result(timeout))
            except TimeoutError:
                raise RequestError(
                    ApiErrorCode.FAILED, f"no answer from the loop process in {timeout:g} s"
                ) from None
        finally:
            with self._lock:
                self._pending.pop(ident, None)

    def _read(self) -> None:
        while (received := channel.receive(self._sock)) is not None:
            message, fds = received
            if message.get("op") == "ready":
                self.listener = socket.socket(fileno=fds[0])
                self.ready.set()
                continue
            with self._lock:
                answer = self._pending.get(message["id"])
            if answer is None:  # its requester timed out
                continue
            if message["ok"]:
                answer.settle(message["reply"])
            else:
                code = ApiErrorCode(message["error"])
                answer.fail(RequestError(code, message["message"]))
        with self._lock:
            self.gone.set()
            pending = list(self._pending.values())
        for answer in pending:
            answer.fail(RequestError(ApiErrorCode.FAILED, "the loop process is gone"))


def run_api(
    sock: socket.socket, snapshot: Snapshot, rig: RigConfig, settings: MoveSettings
) -> None:
    """Serve until the loop process hangs up (it says `ready` once the board is open)."""
    link = LoopLink(sock, snapshot, rig, settings)
    while not link.ready.wait(0.5):
        if link.gone.is_set():
            return
    assert link.listener is not None  # set with `ready`
    log.info("serving the API from process %d", os.getpid())
    api = ApiServer(link.listener, Handlers(link))
    api.start()
    link.gone.wait()
    api.stop()
    link.listener.close()


def fork_api(
    snapshot: Snapshot,
    rig: RigConfig,
    settings: MoveSettings,
    stop_signals: Iterable[signal.Signals],
) -> tuple[int, socket.socket]:
    """Fork the API process; its pid and the loop process's end of the channel.

    Call before any thread is started. The child never returns: it exits 0 once the
    channel ends, 1 if it failed.
    """
    ours, theirs = channel.pair()
    pid = os.fork()
    if pid != 0:
        theirs.close()
        return pid, ours
    code = 1
    try:
        ours.close()
        signals = set(stop_signals)
        for sig in signals:
            signal.signal(sig, signal.SIG_IGN)
        signal.pthread_sigmask(signal.SIG_UNBLOCK, signals)
        run_api(theirs, snapshot, rig, settings)
        code = 0
    except BaseException:
        with contextlib.suppress(BaseException):
            log.exception("the API process failed")
    finally:
        os._exit(code)
