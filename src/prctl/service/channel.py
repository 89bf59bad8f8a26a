"""The local channel between the service's two processes: one message a datagram.

A `SOCK_SEQPACKET` socket pair keeps each message whole and tells either end at once
when the other process is gone (a read returns nothing). What crosses is only the typed
messages of `prctl.service.messages` (the calls, their answers, `Ready`): a send takes
nothing else. `Ready` hands over the listening socket (`SCM_RIGHTS`): the API process
has nothing to serve before the board is open and the socket bound, so a board that
fails to open is refused before anything is served. Sends never raise SIGPIPE: a peer
that is gone is noticed by its reader.
"""

from __future__ import annotations

import socket
from collections.abc import Callable, Sequence
from typing import TypeVar

from prctl.service import messages
from prctl.service.messages import Message

M = TypeVar("M", bound=Message)

#: far above any message (a move request or a reply is a few hundred bytes)
MAX_MESSAGE = 64 * 1024


def pair() -> tuple[socket.socket, socket.socket]:
    """(the loop process's end, the API process's end)."""
    return socket.socketpair(socket.AF_UNIX, socket.SOCK_SEQPACKET)


def send(sock: socket.socket, message: Message, fds: Sequence[int] = ()) -> bool:
    """Send `message` (and the file descriptors `fds`); False when the peer is gone.
    `TypeError` for anything but a message."""
    data = messages.encode(message)
    try:
        socket.send_fds(sock, [data], fds, socket.MSG_NOSIGNAL)
    except OSError:
        return False
    return True


def receive(sock: socket.socket, decode: Callable[[bytes], M]) -> tuple[M, list[int]] | None:
    """The next message, read by `decode` (`messages.to_loop` in the loop process,
    `messages.from_loop` in the API process), and the descriptors sent with it; None
    once the peer is gone or the channel was shut down."""
    try:
        data, fds, _flags, _address = socket.recv_fds(sock, MAX_MESSAGE, 1)
    except OSError:
        return None
    if not data:
        return None
    return decode(data), fds
