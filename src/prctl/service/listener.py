"""The API's listening socket: inherited from systemd, or bound by the service itself."""

from __future__ import annotations

import contextlib
import errno
import logging
import socket
import stat
from collections.abc import Iterator
from pathlib import Path

from prctl.errors import ConfigError, ServiceError

log = logging.getLogger("prctl.service")

SOCKET_MODE = 0o660
#: connections the kernel queues before the API accepts them: a burst of clients
#: (50 polling `status`) must not find the queue full (connect fails with EAGAIN)
BACKLOG = 128


@contextlib.contextmanager
def api_listener(activated: list[socket.socket], path: Path) -> Iterator[socket.socket]:
    """The socket to serve on: the first activated stream socket, else `path` bound here.

    A socket bound here is removed on exit, if the file at `path` is still the one bound
    (a second service may have bound the path since someone removed ours); an activated
    one belongs to systemd.
    """
    streams = [s for s in activated if s.family == socket.AF_UNIX and s.type == socket.SOCK_STREAM]
    chosen = streams[0] if streams else None
    for other in activated:
        if other is not chosen:
            other.close()
    if activated and chosen is None:
        raise ServiceError("socket activation passed no Unix stream socket; check prctl@.socket")
    if chosen is not None:
        log.info("serving on the socket systemd passed (%s)", _name(chosen))
        try:
            yield chosen
        finally:
            chosen.close()
        return
    sock = bind_socket(path)
    bound = _identity(path)
    try:
        yield sock
    finally:
        # Compared while our socket is still open, so its inode is not free for reuse.
        if bound is not None and _identity(path) == bound:
            with contextlib.suppress(FileNotFoundError):
                path.unlink()
        sock.close()


def _identity(path: Path) -> tuple[int, int] | None:
    """The file at `path` (device, inode), not following a link; None if there is none."""
    try:
        info = path.lstat()
    except OSError:
        return None
    return (info.st_dev, info.st_ino)


def bind_socket(path: Path) -> socket.socket:
    """Listen on `path` (mode 0660, its directory made); a stale socket file is replaced."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(
            f"cannot create {path.parent}: {exc.strerror}; give --socket PATH in a "
            "writable directory, or run the service under systemd (prctl@RIG.socket)",
            key="--socket",
        ) from None
    _remove_stale(path)
    sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM | socket.SOCK_CLOEXEC)
    try:
        sock.bind(str(path))
        # Before listen() nobody can connect, so there is no moment with a wider mode.
        path.chmod(SOCKET_MODE)
        sock.listen(BACKLOG)
    except OSError as exc:
        sock.close()
        raise ConfigError(f"cannot listen on {path}: {exc}", key="--socket") from None
    log.info("serving on %s", path)
    return sock


def _remove_stale(path: Path) -> None:
    try:
        mode = path.lstat().st_mode
    except FileNotFoundError:
        return
    if not stat.S_ISSOCK(mode):
        raise ConfigError(f"{path} exists and is not a socket; remove it first", key="--socket")
    probe = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    try:
        probe.connect(str(path))
    except OSError as exc:
        if exc.errno != errno.ECONNREFUSED:
            raise ServiceError(f"cannot check the socket {path}: {exc}") from None
        log.info("removing the stale socket %s", path)
        path.unlink()
        return
    finally:
        probe.close()
    raise ServiceError(
        f"another service is listening on {path}; stop it first, or give another --socket"
    )


def _name(sock: socket.socket) -> str:
    name = sock.getsockname()
    return name.decode(errors="replace") if isinstance(name, bytes) else str(name)
