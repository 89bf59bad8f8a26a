"""`prctl serve` on the simulator in a subprocess, with a test acting as systemd.

Moves run in real time (a service has no virtual time), so the rig here is the
prototype with 50 start samples, a 0.2 s settle and patient of a loaded machine's
stalls (tests.sim.runs.PATIENT), and the moves are short
(`MOVE_TIME`): a move takes about 1.3 s.
"""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from tests.sim.runs import PATIENT, prototype_variant

MOVE_TIME = "1 s"
SETTLE_S = 0.2
THESIS = {"x": "0.1378", "y": "0.1378"}  # TRQJOHN.C's set point (in)


def fast_rig(directory: Path) -> Path:
    """The prototype as rig `fast`: quick start pose, short settle, patient of stalls."""
    changes = {
        'name = "prototype"': 'name = "fast"',
        "start_samples = 2500": "start_samples = 50",
        'settle_time = "1 s"': f'settle_time = "{SETTLE_S} s"',
        **PATIENT,
    }
    return prototype_variant(directory / "fast.toml", changes)


class Notifications:
    """The datagrams a service sends to `$NOTIFY_SOCKET`, each with its arrival time."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self._sock = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
        self._sock.bind(str(path))
        self._sock.settimeout(0.2)
        self.received: list[tuple[float, str]] = []
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while not self._stop.is_set():
            try:
                data = self._sock.recv(4096)
            except TimeoutError:
                continue
            with self._lock:
                self.received.append((time.monotonic(), data.decode()))

    def lines(self, since: float = 0.0) -> list[tuple[float, str]]:
        """(time, line) for every line of every datagram received after `since`."""
        with self._lock:
            got = list(self.received)
        return [(t, line) for t, text in got if t >= since for line in text.split("\n")]

    def pings(self, since: float, until: float) -> list[float]:
        return [t for t, line in self.lines(since) if line == "WATCHDOG=1" and t <= until]

    def wait_for(self, line: str, timeout: float = 20.0, since: float = 0.0) -> float:
        """When `line` arrived (the first after `since`)."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            for t, got in self.lines(since):
                if got == line:
                    return t
            time.sleep(0.01)
        raise AssertionError(f"no {line!r} in {self.lines(since)}")

    def close(self) -> None:
        self._stop.set()
        self._thread.join()
        self._sock.close()


def call(path: Path, request: dict[str, Any], timeout: float = 30.0) -> dict[str, Any]:
    """One request on a new connection; the reply."""
    with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as sock:
        sock.settimeout(timeout)
        sock.connect(str(path))
        sock.sendall(json.dumps(request).encode() + b"\n")
        buffer = b""
        while not buffer.endswith(b"\n"):
            chunk = sock.recv(65536)
            assert chunk, f"the service hung up on {request}"
            buffer += chunk
    reply: dict[str, Any] = json.loads(buffer)
    return reply


def wait_until(predicate: Callable[[], bool], timeout: float, what: str) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return
        time.sleep(0.02)
    raise AssertionError(f"timed out waiting for {what}")


class Service:
    """`prctl serve --rig fast` on `sim://` in `directory`, told to notify this test.

    It binds `directory/api.sock`, unless `command` (e.g. systemd-socket-activate) hands
    it a socket there. As the unit runs it, its moves' loop is at SCHED_FIFO (where the
    test may not, the runner records the refusal and runs without): a loaded machine
    would otherwise make a move lose real time and abort before the test acts on it.
    """

    def __init__(
        self,
        directory: Path,
        *args: str,
        watchdog_usec: int | None = 1_000_000,
        command: tuple[str, ...] = (),
    ) -> None:
        self.directory = directory
        self.socket = directory / "api.sock"
        self.runs = directory / "runs"
        self.rig = fast_rig(directory)
        self.notify = Notifications(directory / "notify")
        env = {**os.environ, "NOTIFY_SOCKET": str(self.notify.path)}
        if watchdog_usec is not None:
            env["WATCHDOG_USEC"] = str(watchdog_usec)
        serve = [sys.executable, "-m", "prctl", "serve", "--rig", str(self.rig)]
        serve += ["--rt-priority", "10"]
        if not command:
            serve += ["--socket", str(self.socket)]
        # Files, not pipes: a full pipe would block the service's logging.
        with (directory / "stdout").open("w") as out, (directory / "stderr").open("w") as err:
            self.process = subprocess.Popen(
                [*command, *serve, "--runs-dir", str(self.runs), *args],
                env=env,
                stdin=subprocess.DEVNULL,
                stdout=out,
                stderr=err,
            )

    def wait_ready(self, timeout: float = 30.0) -> float:
        try:
            return self.notify.wait_for("READY=1", timeout)
        except AssertionError:
            self.kill()
            raise AssertionError(self.output()) from None

    def call(self, op: str, **fields: Any) -> dict[str, Any]:
        return call(self.socket, {"op": op, **fields})

    def start_move(self, **fields: Any) -> Path:
        """A move (the thesis's point, a short one); its run directory once it started."""
        reply = self.call("move", **({"move_time": MOVE_TIME} | THESIS | fields))
        assert reply["ok"] is True, reply
        assert reply["state"] == "started"
        return Path(reply["run_dir"])

    def wait_idle(self, timeout: float = 20.0) -> dict[str, Any]:
        replies: list[dict[str, Any]] = []

        def idle() -> bool:
            replies.append(self.call("status"))
            return bool(replies[-1]["state"] == "idle")

        wait_until(idle, timeout, "the service to be idle")
        return replies[-1]

    def stop(self, signum: signal.Signals = signal.SIGTERM, timeout: float = 20.0) -> int:
        if self.process.poll() is None:
            self.process.send_signal(signum)
        try:
            self.process.wait(timeout)
        finally:
            self.notify.close()
        return self.process.returncode

    def api_pid(self, timeout: float = 10.0) -> int:
        """The API process's pid, as the service logs it once it serves."""
        prefix = "serving the API from process "
        found: list[int] = []

        def logged() -> bool:
            lines = self.output()[1].splitlines()
            found.extend(
                int(line.removeprefix(prefix)) for line in lines if line.startswith(prefix)
            )
            return bool(found)

        wait_until(logged, timeout, "the API process's pid in the log")
        return found[0]

    def wait_moving(self, timeout: float = 10.0) -> None:
        """Until the running move's table plays (its first ticks ran)."""

        def moving() -> bool:
            move = self.call("status").get("move")
            return bool(move and move["progress"] and move["progress"]["stage"] == "move")

        wait_until(moving, timeout, "the move to play")

    def output(self) -> tuple[str, str]:
        """What the service printed (its log is on stderr)."""
        return (self.directory / "stdout").read_text(), (self.directory / "stderr").read_text()

    def kill(self) -> None:
        if self.process.poll() is None:
            self.process.kill()
            self.process.wait()
        self.notify.close()
