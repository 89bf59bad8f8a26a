"""The notify and socket-activation protocols, against a test acting as systemd."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
from pathlib import Path

import pytest

from prctl.service.systemd import Notifier, listen_sockets

#: multi-process: systemd's notify and socket protocol
pytestmark = pytest.mark.slow


@pytest.fixture
def notify_socket(tmp_path: Path) -> tuple[socket.socket, str]:
    path = str(tmp_path / "notify")
    sock = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
    sock.bind(path)
    sock.settimeout(2)
    return sock, path


def test_notifications_reach_the_socket(notify_socket: tuple[socket.socket, str]) -> None:
    sock, path = notify_socket
    notifier = Notifier({"NOTIFY_SOCKET": path})
    notifier.ready("board open, outputs zeroed")
    notifier.watchdog()
    notifier.stopping("zeroing")
    got = [sock.recv(4096).decode() for _ in range(3)]
    assert got == [
        "READY=1\nSTATUS=board open, outputs zeroed",
        "WATCHDOG=1",
        "STOPPING=1\nSTATUS=zeroing",
    ]


def test_abstract_socket_address() -> None:
    name = f"prctl-test-{os.getpid()}"
    sock = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
    sock.bind("\0" + name)
    sock.settimeout(2)
    Notifier({"NOTIFY_SOCKET": "@" + name}).status("hello")
    assert sock.recv(100) == b"STATUS=hello"


def test_without_systemd_nothing_is_sent() -> None:
    notifier = Notifier({})
    assert not notifier.enabled
    notifier.ready("x")  # must not raise
    assert notifier.watchdog_interval is None


@pytest.mark.parametrize(
    ("env", "interval"),
    [
        ({"WATCHDOG_USEC": "2000000"}, 1.0),
        ({"WATCHDOG_USEC": "2000000", "WATCHDOG_PID": str(os.getpid())}, 1.0),
        ({"WATCHDOG_USEC": "2000000", "WATCHDOG_PID": "1"}, None),
        ({"WATCHDOG_USEC": "0"}, None),
        ({"WATCHDOG_USEC": "soon"}, None),
    ],
)
def test_watchdog_interval_is_half_the_timeout(env: dict[str, str], interval: float | None) -> None:
    assert Notifier(env).watchdog_interval == interval


def test_listen_sockets_takes_inherited_fds_for_this_process_only() -> None:
    code = (
        "import os\n"
        "from prctl.service.systemd import listen_sockets\n"
        "os.environ['LISTEN_PID'] = str(os.getpid())\n"
        "socks = listen_sockets()\n"
        "name = socks[0].getsockname()\n"
        "print(len(socks), name == b'\\0prctl-listen-test', 'LISTEN_FDS' in os.environ)\n"
    )
    server = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    server.bind("\0prctl-listen-test")
    server.listen()
    fd = server.fileno()
    result = subprocess.run(
        [sys.executable, "-c", f"import os; os.dup2({fd}, 3); exec({code!r})"],
        env={**os.environ, "LISTEN_FDS": "1"},
        pass_fds=(fd,),
        capture_output=True,
        text=True,
        check=True,
    )
    assert result.stdout.split() == ["1", "True", "False"]
    env = {"LISTEN_PID": "1", "LISTEN_FDS": "1"}
    assert listen_sockets(env) == []
    assert env == {}
