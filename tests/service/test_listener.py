"""The API socket: passed by socket activation, or bound by the service (mode, stale files)."""

from __future__ import annotations

import socket
import stat
from pathlib import Path

import pytest

from prctl.errors import ConfigError, ServiceError
from prctl.service.listener import api_listener, bind_socket
from tests.service.live import Service, call, wait_until


def test_socket_activation_under_systemd_socket_activate(tmp_path: Path) -> None:
    path = tmp_path / "api.sock"
    # systemd-socket-activate binds the path and starts the service at the first
    # connection, handing it the listening socket as fd 3 (LISTEN_FDS=1); it passes
    # on only the environment named with -E.
    passed = [
        item for name in ("PYTHONPATH", "NOTIFY_SOCKET", "WATCHDOG_USEC") for item in ("-E", name)
    ]
    live = Service(
        tmp_path,
        "--socket",
        str(tmp_path / "unused.sock"),
        command=("systemd-socket-activate", "-l", str(path), *passed),
    )
    try:
        wait_until(path.exists, 10, "systemd-socket-activate to listen")
        reply = call(path, {"op": "status"})
        assert reply["ok"] is True and reply["state"] == "idle"
        live.wait_ready()
        assert not (tmp_path / "unused.sock").exists()  # the passed socket was used
        assert "serving on the socket systemd passed" in live.output()[1]
        assert live.stop() == 0
    finally:
        live.kill()


def test_a_bound_socket_is_0660_and_removed_on_exit(tmp_path: Path) -> None:
    path = tmp_path / "run" / "prctl" / "rig.sock"
    with api_listener([], path) as sock:
        assert stat.S_IMODE(path.stat().st_mode) == 0o660
        with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as client:
            client.connect(str(path))
        assert sock.getsockname() == str(path)
    assert not path.exists()


def test_a_stale_socket_file_is_replaced(tmp_path: Path) -> None:
    path = tmp_path / "rig.sock"
    dead = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    dead.bind(str(path))
    dead.close()  # the file stays; nothing listens
    sock = bind_socket(path)
    try:
        with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as client:
            client.connect(str(path))
    finally:
        sock.close()


def test_a_live_socket_is_not_taken_over(tmp_path: Path) -> None:
    path = tmp_path / "rig.sock"
    other = bind_socket(path)
    try:
        with pytest.raises(ServiceError, match="another service is listening on"):
            bind_socket(path)
    finally:
        other.close()


def test_a_file_that_is_not_a_socket_is_left_alone(tmp_path: Path) -> None:
    path = tmp_path / "rig.sock"
    path.write_text("precious")
    with pytest.raises(ConfigError, match="exists and is not a socket"):
        bind_socket(path)
    assert path.read_text() == "precious"


def test_an_activated_socket_is_preferred_and_left_to_systemd(tmp_path: Path) -> None:
    passed = tmp_path / "passed.sock"
    server = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    server.bind(str(passed))
    server.listen()
    datagram = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
    with api_listener([datagram, server], tmp_path / "own.sock") as sock:
        assert sock is server
        assert datagram.fileno() == -1  # the one it cannot use is closed
    assert passed.exists() and not (tmp_path / "own.sock").exists()
    only_datagrams = [socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)]
    with (
        pytest.raises(ServiceError, match="no Unix stream socket"),
        api_listener(only_datagrams, passed),
    ):
        pass


def test_stopping_leaves_a_socket_another_service_bound_at_the_same_path(tmp_path: Path) -> None:
    path = tmp_path / "rig.sock"
    with api_listener([], path):
        path.unlink()  # someone removes our live socket file...
        second = bind_socket(path)  # ...and a second service binds the path
    try:
        assert stat.S_ISSOCK(path.lstat().st_mode)  # stopping the first left it
        with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as client:
            client.connect(str(path))
    finally:
        second.close()
