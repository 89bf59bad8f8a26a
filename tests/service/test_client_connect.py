"""The client's connect: a full listen queue (a flood of others) is waited out, not fatal."""

from __future__ import annotations

import contextlib
import socket
import threading
import time
from pathlib import Path

import pytest

from prctl.service.client import ServiceClient

#: multi-process: a service started per test
pytestmark = pytest.mark.slow


def test_a_full_listen_queue_is_retried_until_the_service_accepts(tmp_path: Path) -> None:
    path = tmp_path / "api.sock"
    listener = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    listener.bind(str(path))
    listener.listen(0)
    queued = []
    with contextlib.ExitStack() as stack:
        stack.callback(listener.close)
        # fill the queue: the next connect of a socket with a timeout fails with EAGAIN
        while True:
            sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
            stack.callback(sock.close)
            sock.setblocking(False)
            try:
                sock.connect(str(path))
            except BlockingIOError:
                break
            queued.append(sock)

        def accept_later() -> None:
            time.sleep(0.3)
            for _ in range(len(queued) + 1):
                conn, _ = listener.accept()
                stack.callback(conn.close)

        thread = threading.Thread(target=accept_later)
        thread.start()
        started = time.monotonic()
        with ServiceClient(path, timeout=5):
            waited = time.monotonic() - started
        thread.join()
    assert waited > 0.2  # it had to wait for the accept
