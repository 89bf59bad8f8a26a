"""The socket side of the service: connections, request lines, replies.

Each connection is served by its own thread, so a slow or hostile client never holds up
another, and nothing here touches the loop: the handler only reads the snapshot or
forwards a job. The caps, so that no client can exhaust the service:

- a request must arrive whole within `REQUEST_DEADLINE_S` of the connection's accept
  or of the previous reply (a byte trickled now and then does not extend it), and at
  most `MAX_REQUEST` bytes; otherwise a hang-up or a `too-large` reply;
- `MAX_CONNECTIONS` ordinary connections at once; beyond them `RESERVED_CONNECTIONS`
  more, each for one `status` or `abort` sent within `RESERVED_DEADLINE_S` (anything
  else is told `busy`). When those are full too, the one waiting longest for its line
  is hung up to make room: `status` and `abort` are always served, however many
  connections others hold.

Errors are replies or hang-ups, never an exception out of the server.
"""

from __future__ import annotations

import contextlib
import socket
import threading
import time
from collections.abc import Callable

from prctl.errors import ApiErrorCode
from prctl.service.protocol import (
    MAX_REQUEST,
    AbortRequest,
    Request,
    RequestError,
    StatusRequest,
    parse_request,
    refused,
)

Handler = Callable[[Request], bytes]

REQUEST_DEADLINE_S = 10.0
MAX_CONNECTIONS = 16
RESERVED_CONNECTIONS = 4
RESERVED_DEADLINE_S = 1.0


class _TooLargeError(Exception):
    """A request line over `MAX_REQUEST` bytes."""


class ApiServer:
    def __init__(
        self,
        listener: socket.socket,
        handler: Handler,
        *,
        deadline: float = REQUEST_DEADLINE_S,
        max_connections: int = MAX_CONNECTIONS,
        reserved: int = RESERVED_CONNECTIONS,
        reserved_deadline: float = RESERVED_DEADLINE_S,
    ) -> None:
        self._listener = listener
        self._handler = handler
        self._deadline = deadline
        self._slots = threading.BoundedSemaphore(max_connections)
        self._reserved = reserved
        self._reserved_deadline = reserved_deadline
        #: the reserved connections still waiting for their line, and since when
        self._waiting: dict[socket.socket, float] = {}
        self._waiting_lock = threading.Lock()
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
            if self._slots.acquire(blocking=False):
                serve = self._serve
            elif self._reserve(conn):
                serve = self._serve_reserved
            else:
                with contextlib.suppress(OSError):
                    conn.sendall(refused(ApiErrorCode.BUSY, "too many connections; try again"))
                conn.close()
                continue
            threading.Thread(target=serve, args=(conn,), daemon=True).start()

    def _serve(self, conn: socket.socket) -> None:
        try:
            buffer = b""
            while not self._stopping.is_set():
                line, buffer = self._read_line(conn, buffer, self._deadline)
                if line is None:
                    return
                conn.sendall(self._reply(line))
        except _TooLargeError:
            with contextlib.suppress(OSError):
                conn.sendall(refused(ApiErrorCode.TOO_LARGE, f"request over {MAX_REQUEST} bytes"))
        except OSError:
            return
        finally:
            conn.close()
            self._slots.release()

    def _reserve(self, conn: socket.socket) -> bool:
        """Take a reserved slot for `conn`, hanging up the longest waiting if need be."""
        if self._reserved < 1:
            return False
        with self._waiting_lock:
            if len(self._waiting) >= self._reserved:
                oldest = min(self._waiting, key=self._waiting.__getitem__)
                del self._waiting[oldest]
                # its thread's read then ends and it closes the connection
                with contextlib.suppress(OSError):
                    oldest.shutdown(socket.SHUT_RDWR)
            self._waiting[conn] = time.monotonic()
        return True

    def _serve_reserved(self, conn: socket.socket) -> None:
        try:
            line, _ = self._read_line(conn, b"", self._reserved_deadline)
            with self._waiting_lock:
                evicted = self._waiting.pop(conn, None) is None
            if line is None or evicted:
                return
            conn.sendall(self._reply(line, reserved=True))
        except (_TooLargeError, OSError):
            return
        finally:
            with self._waiting_lock:
                self._waiting.pop(conn, None)
                conn.close()

    def _read_line(
        self, conn: socket.socket, buffer: bytes, within: float
    ) -> tuple[bytes | None, bytes]:
        """The next line (None: the client hung up or missed the deadline), and the rest."""
        deadline = time.monotonic() + within
        while b"\n" not in buffer:
            if len(buffer) > MAX_REQUEST:
                raise _TooLargeError
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                return None, buffer
            conn.settimeout(remaining)
            try:
                chunk = conn.recv(65536)
            except TimeoutError:
                return None, buffer
            if not chunk:
                return None, buffer
            buffer += chunk
        # the reply, too, must leave within a deadline: a client that never reads
        conn.settimeout(within)
        line, rest = buffer.split(b"\n", 1)
        return line, rest

    def _reply(self, line: bytes, *, reserved: bool = False) -> bytes:
        try:
            request = parse_request(line.rstrip(b"\r"))
            if reserved and not isinstance(request, StatusRequest | AbortRequest):
                raise RequestError(
                    ApiErrorCode.BUSY,
                    "too many connections: only status and abort are served now; try again",
                )
            return self._handler(request)
        except RequestError as exc:
            return refused(exc.code, exc.message)
        except Exception as exc:  # a handler bug must not take the service down
            return refused(ApiErrorCode.FAILED, f"{type(exc).__name__}: {exc}")
