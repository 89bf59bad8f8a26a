"""The loop process's end of the channel: the API process's requests to the controller.

One thread reads the channel and hands each request to the controller, which only sets
a flag or queues a job; it never waits for a job (an abort must get through while a
move starts), so each job's answer is sent back from the thread that settles it. The
API process forwards at most one job and one abort at a time, so this thread wakes a
few times per move however many requests the API serves.
"""

from __future__ import annotations

import contextlib
import socket
import threading
from concurrent.futures import Future

from prctl.service import channel, messages
from prctl.service.controller import Controller
from prctl.service.messages import AbortCall, FromLoop, MoveCall, Ready, Refused, Replied, ToLoop
from prctl.service.protocol import RequestError
from prctl.service.replies import Started, Zeroed

ABORT_REASON = "abort requested over the API"


class LoopEnd:
    def __init__(self, sock: socket.socket, controller: Controller) -> None:
        self._sock = sock
        self._controller = controller
        self._thread = threading.Thread(target=self._run, name="prctl-channel", daemon=True)

    def start(self) -> None:
        self._thread.start()

    @property
    def native_id(self) -> int:
        """The channel thread's id (once started), for its real-time priority."""
        assert self._thread.native_id is not None
        return self._thread.native_id

    @property
    def alive(self) -> bool:
        """False once the API process is gone (or the channel was closed)."""
        return self._thread.is_alive()

    def ready(self, listener: socket.socket) -> None:
        """The board is open: the API process may serve `listener` (a copy is sent)."""
        channel.send(self._sock, Ready(), [listener.fileno()])

    def close(self) -> None:
        """Hang up: the API process sees the channel end and exits."""
        with contextlib.suppress(OSError):
            self._sock.shutdown(socket.SHUT_RDWR)
        self._thread.join(timeout=2)
        self._sock.close()

    def _run(self) -> None:
        while (received := channel.receive(self._sock, messages.to_loop)) is not None:
            self._handle(received[0])

    def _handle(self, call: ToLoop) -> None:
        controller = self._controller
        answer: Future[Started] | Future[Zeroed]
        try:
            if isinstance(call, AbortCall):
                self._send(Replied(call.id, controller.abort(ABORT_REASON)))
                return
            if isinstance(call, MoveCall):
                answer = controller.begin_move(
                    call.target, call.mode, call.move_time_s, call.label, call.pacing
                ).answer
            else:
                answer = controller.begin_zero().answer
        except RequestError as exc:
            self._send(Refused.of(call.id, exc))
            return
        # at once if answered already, else on the thread that answers it
        answer.add_done_callback(lambda settled: self._answered(call.id, settled))

    def _answered(self, ident: int, answer: Future[Started] | Future[Zeroed]) -> None:
        try:
            reply = answer.result(0)
        except RequestError as exc:
            self._send(Refused.of(ident, exc))
            return
        self._send(Replied(ident, reply))

    def _send(self, message: FromLoop) -> None:
        channel.send(self._sock, message)
