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
from typing import Any

from prctl.errors import ApiErrorCode
from prctl.runner import Target
from prctl.service import channel
from prctl.service.answer import Answer
from prctl.service.controller import Controller
from prctl.service.protocol import RequestError
from prctl.service.replies import Reply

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
        channel.send(self._sock, {"op": "ready"}, [listener.fileno()])

    def close(self) -> None:
        """Hang up: the API process sees the channel end and exits."""
        with contextlib.suppress(OSError):
            self._sock.shutdown(socket.SHUT_RDWR)
        self._thread.join(timeout=2)
        self._sock.close()

    def _run(self) -> None:
        while (received := channel.receive(self._sock)) is not None:
            self._handle(received[0])

    def _handle(self, message: dict[str, Any]) -> None:
        ident = message["id"]
        controller = self._controller
        try:
            op = message["op"]
            if op == "abort":
                self._reply(ident, controller.abort(ABORT_REASON))
                return
            answer: Answer[Any]
            if op == "move":
                target = Target(message["x_m"], message["y_m"], message["x"], message["y"])
                job = controller.begin_move(
                    target, message["mode"], message["move_time_s"], message["label"]
                )
                answer = job.answer
            elif op == "zero":
                answer = controller.begin_zero().answer
            else:
                raise RequestError(ApiErrorCode.FAILED, f"the loop process has no {op!r}")
        except RequestError as exc:
            self._refuse(ident, exc)
            return
        answer.when_done(lambda settled: self._answered(ident, settled))

    def _answered(self, ident: int, answer: Answer[Any]) -> None:
        try:
            reply: Reply = answer.result(0)
        except RequestError as exc:
            self._refuse(ident, exc)
            return
        self._reply(ident, reply)

    def _reply(self, ident: int, reply: Reply) -> None:
        channel.send(self._sock, {"id": ident, "ok": True, "reply": reply.to_json()})

    def _refuse(self, ident: int, exc: RequestError) -> None:
        message = {"id": ident, "ok": False, "error": exc.code, "message": exc.message}
        channel.send(self._sock, message)
