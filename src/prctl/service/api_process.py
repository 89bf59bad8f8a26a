"""The service's API process: connections, JSON, status and the record listing.

`prctl serve` forks this process before it opens the board (no thread exists yet, so
the fork copies no lock held mid-call), and hands it the listening socket once the
board is open (`prctl.service.channel`). It serves the socket with `ApiServer` and
`Handlers`, whose backend is `LoopLink`: `status` reads the snapshot the loop publishes
(`prctl.service.snapshot`), and only a move, a zero or an abort crosses the channel to
the loop process (as the calls of `prctl.service.messages`), one job and one abort at
a time, the rest refused here as busy. Whatever the clients send, the loop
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
from concurrent.futures import Future
from typing import Any

from prctl.config import RigConfig
from prctl.errors import ApiErrorCode
from prctl.records.schema import Mode, Pacing
from prctl.runner import Target
from prctl.service import channel, messages
from prctl.service.controller import MoveSettings
from prctl.service.handlers import Handlers
from prctl.service.messages import (
    AbortCall,
    JobReply,
    MoveCall,
    Ready,
    Replied,
    ToLoop,
    ZeroCall,
    busy_refusal,
)
from prctl.service.protocol import RequestError
from prctl.service.replies import Aborting, Forwarded
from prctl.service.server import ApiServer
from prctl.service.snapshot import Snapshot

log = logging.getLogger("prctl.service")

#: the key of the publication time (time.monotonic(), the same clock in both processes)
PUBLISHED_AT = "published_at"
#: how long a move or a zero waits for the loop process's answer (a move's comes once
#: its first tick ran, after the start pose is measured and the table planned)
ANSWER_TIMEOUT_S = 120.0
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
        self._pending: dict[int, Future[JobReply]] = {}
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

    def move(
        self,
        target: Target,
        mode: Mode,
        move_time: float | None,
        label: str,
        pacing: Pacing = "auto",
    ) -> JobReply:
        return self._job_call(MoveCall(next(self._ids), target, mode, move_time, label, pacing))

    def zero(self) -> JobReply:
        return self._job_call(ZeroCall(next(self._ids)))

    def abort(self, reason: str) -> JobReply:
        """Forwarded while a move runs that is not yet aborting (or a job is being
        handed over); answered here otherwise, as the controller would."""
        del reason  # the loop process words it: the API's is the only abort it takes
        with self._abort:
            move = self._state().get("move")
            if move is not None and move["aborting"]:
                return Aborting(move["run_dir"])
            if move is None and not self._job.locked():
                raise RequestError(ApiErrorCode.IDLE, "no move is running; nothing to abort")
            return self._call(AbortCall(next(self._ids)), ABORT_TIMEOUT_S)

    def _state(self) -> dict[str, Any]:
        status: dict[str, Any] = json.loads(self._snapshot.read())
        age = time.monotonic() - status.pop(PUBLISHED_AT)
        if status["inputs"] is not None:
            status["inputs"]["age_s"] += age
        return status

    def _job_call(self, call: MoveCall | ZeroCall) -> JobReply:
        if not self._job.acquire(blocking=False):
            raise RequestError(
                ApiErrorCode.BUSY, "another move or zero is being handed over; try again"
            )
        try:
            status = self._state()
            move = status.get("move")
            run_dir = None if move is None else move["run_dir"]
            # the controller would refuse the same: no message for the loop process
            refusal = busy_refusal(status["stopping"], status["state"], run_dir)
            if refusal is not None:
                raise refusal
            return self._call(call, ANSWER_TIMEOUT_S)
        finally:
            self._job.release()

    def _call(self, call: ToLoop, timeout: float) -> JobReply:
        answer: Future[JobReply] = Future()
        with self._lock:
            if self.gone.is_set():
                raise RequestError(ApiErrorCode.FAILED, "the loop process is gone")
            self._pending[call.id] = answer
        try:
            channel.send(self._sock, call)
            try:
                return answer.result(timeout)
            except TimeoutError:
                raise RequestError(
                    ApiErrorCode.FAILED, f"no answer from the loop process in {timeout:g} s"
                ) from None
        finally:
            with self._lock:
                self._pending.pop(call.id, None)

    def _read(self) -> None:
        while (received := channel.receive(self._sock, messages.from_loop)) is not None:
            message, fds = received
            if isinstance(message, Ready):
                self.listener = socket.socket(fileno=fds[0])
                self.ready.set()
                continue
            with self._lock:
                answer = self._pending.get(message.id)
            if answer is None:  # its requester timed out
                continue
            if isinstance(message, Replied):
                answer.set_result(message.reply)
            else:
                answer.set_exception(message.error())
        with self._lock:
            self.gone.set()
            pending = list(self._pending.values())
        for answer in pending:
            answer.set_exception(RequestError(ApiErrorCode.FAILED, "the loop process is gone"))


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
