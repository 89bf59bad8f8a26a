"""The clients' side of the API: one connection, a request a line, errors as exceptions.

Imports only the standard library, `prctl.errors`, `prctl.closing` and the replies' checks,
so `prctl status` stays quick.
"""

from __future__ import annotations

import errno
import json
import socket
import time
from pathlib import Path
from typing import Any

from prctl.closing import Closing
from prctl.errors import MalformedReplyError, ServiceUnavailableError
from prctl.service.shapes import MAX_REPLY, parse_reply

SOCKET_DIR = Path("/run/prctl")
#: a move's reply waits for the start pose (2500 board reads on the MCC board)
REPLY_TIMEOUT_S = 60.0
#: how long connecting retries while the service's queue of new connections is full
CONNECT_TIMEOUT_S = 5.0
CONNECT_RETRY_S = 0.01


def rig_instance(rig: str) -> str:
    """The systemd instance of a rig given as on the command line (a name, or a TOML path):
    `prctl@INSTANCE.service`, its socket `/run/prctl/INSTANCE.sock`."""
    return Path(rig).name.removesuffix(".toml") or "rig"


def rig_socket(rig: str) -> Path:
    """The default socket of a rig given as on the command line (a name, or a TOML path)."""
    return SOCKET_DIR / f"{rig_instance(rig)}.sock"


class ServiceClient(Closing):
    """A connection to the service on `path`; `call` sends a request, returns the reply."""

    def __init__(
        self,
        path: Path,
        timeout: float = REPLY_TIMEOUT_S,
        *,
        rig: str | None = None,
        socket_given: bool = True,
    ) -> None:
        """`rig` and `socket_given` (`--rig`, `--socket`) shape the hint when nothing answers."""
        self.path = path
        self._sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        self._sock.settimeout(timeout)
        self._buffer = b""
        try:
            self._connect(min(timeout, CONNECT_TIMEOUT_S))
        except OSError as exc:
            self._sock.close()
            raise unavailable(path, exc, rig=rig, socket_given=socket_given) from None

    def _connect(self, within: float) -> None:
        """Connect, retrying while the listen queue is full (EAGAIN: others flood it)."""
        deadline = time.monotonic() + within
        while True:
            try:
                self._sock.connect(str(self.path))
                return
            except BlockingIOError as exc:
                if exc.errno != errno.EAGAIN or time.monotonic() > deadline:
                    raise
            time.sleep(CONNECT_RETRY_S)

    def call(self, op: str, **fields: Any) -> dict[str, Any]:
        """The reply's fields, their shape checked (`shapes`); a refusal raises
        `ServiceRefusedError`, a reply of the wrong shape `MalformedReplyError`."""
        line = json.dumps({"op": op, **{k: v for k, v in fields.items() if v is not None}})
        try:
            self._sock.sendall(line.encode() + b"\n")
            while b"\n" not in self._buffer:
                if len(self._buffer) > MAX_REPLY:
                    raise MalformedReplyError(
                        f"malformed reply from the service: {op} is over {MAX_REPLY} bytes"
                    )
                chunk = self._sock.recv(65536)
                if not chunk:
                    raise ConnectionResetError("the service closed the connection")
                self._buffer += chunk
        except OSError as exc:
            raise self._gone(exc) from None
        reply_line, self._buffer = self._buffer.split(b"\n", 1)
        return parse_reply(op, reply_line)

    def close(self) -> None:
        self._sock.close()

    def _gone(self, exc: OSError) -> ServiceUnavailableError:
        what = "no answer in time" if isinstance(exc, TimeoutError) else str(exc)
        return ServiceUnavailableError(
            f"lost the prctl service on {self.path}: {what}", socket_path=str(self.path)
        )


def unavailable(
    path: Path, exc: OSError, *, rig: str | None = None, socket_given: bool = True
) -> ServiceUnavailableError:
    """Why nothing answers on `path`, and what to do about it, in one line.

    The unit to start is the rig's (`prctl@RIG.socket`), never one made of the socket's
    file name; `--socket` is suggested only to a client that did not give it.
    """
    if isinstance(exc, PermissionError):
        return ServiceUnavailableError(
            f"no permission to use {path}: join the prctl group "
            "(sudo usermod -aG prctl $USER, then log in again)",
            socket_path=str(path),
        )
    if isinstance(exc, FileNotFoundError):
        why = f"{path} does not exist"
    elif isinstance(exc, ConnectionRefusedError):
        why = f"nothing listens on {path}"
    else:
        why = f"cannot connect to {path} ({exc.strerror or exc})"
    unit = f"prctl@{rig_instance(rig)}.socket" if rig is not None else "prctl@RIG.socket"
    hint = f"start it with `sudo systemctl enable --now {unit}`"
    if rig is None:
        hint += " (RIG: the rig's name)"
    if not socket_given:
        hint += ", or give --socket PATH if it listens elsewhere"
    return ServiceUnavailableError(
        f"no prctl service for this rig: {why}; {hint}", socket_path=str(path)
    )
