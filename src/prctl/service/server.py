"""The socket side of the service: connections, request lines, replies.

Each connection is served by its own thread, so a slow or hostile client never holds up
another, and nothing here touches the control thread: the handler only reads state and
sets flags. A line over the size limit, a client idle mid-request, or too many
connections get an error reply or a hang-up, never an exception out of the server.
"""

from __future__ import annotations

import contextlib
import socket
import threading
from collections.abc import Callable

from prctl.errors import ApiErrorCode
from prctl.service.protocol import MAX_REQUEST, Request, RequestError, parse_request, refused

Handler = Callable[[Request], bytes]

IDLE_TIMEOUT_S = 30.0
MAX_CONNECTIONS = 16


class ApiServer:
    def __init__(
        self,
        listener: socket.socket,
        handler: Handler,
        *,
        idle_timeout: float = IDLE_TIMEOUT_S,
        max_connections: int = MAX_CONNECTIONS,
    ) -> None:
        self._listener = listener
        self._handler = handler
        self._idle_timeout = idle_timeout
        self._slots = threading.BoundedSemaphore(max_connections)
        self._stopping = threading.Event()
        self._thread: threading.Thread | None = None

    def start(self) -> None:
        self._listener.settimeout(0.2)
        self._thread = threading.Thread(target=self._accept_loop, name="prctl-api", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        self._stopping.set()
        if self._thread is not None:
            self._thread.join(timeout=2)

    def _accept_loop(self) -> None:
        while not self._stopping.is_set():
            try:
                conn, _ = self._listener.accept()
            except TimeoutError:
                continue
            except OSError:
                if self._stopping.is_set():
                    return
                continue
            if not self._slots.acquire(blocking=False):
                with contextlib.suppress(OSError):
                    conn.sendall(refused(ApiErrorCode.BUSY, "too many connections; try again"))
                conn.close()
                continue
            threading.Thread(target=self._serve, args=(conn,), daemon=True).start()

    def _serve(self, conn: socket.socket) -> None:
        try:
            conn.settimeout(self._idle_timeout)
            buffer = b""
            while not self._stopping.is_set():
                try:
                    chunk = conn.recv(65536)
                except (TimeoutError, OSError):
                    return
                if not chunk:
                    return
                buffer += chunk
                while b"\n" in buffer:
                    line, buffer = buffer.split(b"\n", 1)
                    conn.sendall(self._reply(line))
                if len(buffer) > MAX_REQUEST:
                    conn.sendall(
                        refused(ApiErrorCode.TOO_LARGE, f"request over {MAX_REQUEST} bytes")
                    )
                    return
        except OSError:
            return
        finally:
            conn.close()
            self._slots.release()

    def _reply(self, line: bytes) -> bytes:
        try:
            return self._handler(parse_request(line.rstrip(b"\r")))
        except RequestError as exc:
            return refused(exc.code, exc.message)
        except Exception as exc:  # a handler bug must not take the service down
            return refused(ApiErrorCode.FAILED, f"{type(exc).__name__}: {exc}")
