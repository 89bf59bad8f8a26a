"""The local channel between the service's two processes: one JSON message a datagram.

A `SOCK_SEQPACKET` socket pair keeps each message whole and tells either end at once
when the other process is gone (a read returns nothing). The API process sends
requests (`move`, `zero`, `abort`, each with an `id`); the loop process answers each
id once, and says `ready` once the board is open, handing over the listening socket
with it (`SCM_RIGHTS`): the API process has nothing to serve before the board is open
and the socket bound, so a board that fails to open is refused before anything is
served. Sends never raise SIGPIPE: a peer that is gone is noticed by its reader.
"""

from __future__ import annotations

import json
import socket
from typing import Any

#: far above any message (a move request or a reply is a few hundred bytes)
MAX_MESSAGE = 64 * 1024


def pair() -> tuple[socket.socket, socket.socket]:
    """(the loop process's end, the API process's end)."""
    return socket.socketpair(socket.AF_UNIX, socket.SOCK_SEQPACKET)


def send(sock: socket.socket, message: dict[str, Any], fds: list[int] | None = None) -> bool:
    """Send `message` (and the file descriptors `fds`); False when the peer is gone."""
    data = json.dumps(message, allow_nan=False).encode()
    try:
        socket.send_fds(sock, [data], fds or [], socket.MSG_NOSIGNAL)
    except OSError:
        return False
    return True


def receive(sock: socket.socket) -> tuple[dict[str, Any], list[int]] | None:
    """The next message and the descriptors sent with it; None once the peer is gone
    or the channel was shut down."""
    try:
        data, fds, _flags, _address = socket.recv_fds(sock, MAX_MESSAGE, 1)
    except OSError:
        return None
    if not data:
        return None
    message: dict[str, Any] = json.loads(data)
    return message, fds
