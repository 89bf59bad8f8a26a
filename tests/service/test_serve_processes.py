"""The loop alone in its process: the API process can stall or die, the loop goes on
or stops cleanly; every stop signal ends a move at a tick boundary with the outputs zeroed."""

from __future__ import annotations

import os
import signal
import socket
import time
from pathlib import Path
from typing import Any

import pytest

from tests.service.live import Service, call, wait_until
from tests.sim.runs import STOP_SIGNALS, meta

#: multi-process: the service's two processes
pytestmark = pytest.mark.slow


def gone(pid: int) -> bool:
    """Whether `pid` has exited (a zombie not yet reaped counts as exited)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except FileNotFoundError:
        return True
    return state in ("Z", "X")


def final_meta(run_dir: Path, timeout: float = 20.0) -> dict[str, Any]:
    """The record once its move has ended, read from disk (the API may not answer)."""
    wait_until(lambda: meta(run_dir)["status"] != "running", timeout, "the record to be final")
    return meta(run_dir)


@pytest.mark.parametrize("signum", STOP_SIGNALS, ids=lambda s: s.name)
def test_each_stop_signal_mid_move_ends_it_zeroed_and_stops_the_service(
    tmp_path: Path, signum: signal.Signals
) -> None:
    live = Service(tmp_path)
    try:
        live.wait_ready()
        api = live.api_pid()
        run_dir = live.start_move(move_time="3 s")
        live.wait_moving()
        code = live.stop(signum)
    finally:
        live.kill()
    assert code == 0, live.output()
    m = meta(run_dir)
    assert (m["status"], m["outputs_zeroed"]) == ("aborted", True)
    assert m["reason"] == f"{signum.name} received: the service is stopping"
    assert m["timing"]["ticks"] < m["timing"]["table_ticks"]  # stopped mid-move
    lines = [line for _, line in live.notify.lines()]
    assert f"STATUS=stopping ({signum.name}): aborting any move, zeroing the outputs" in lines
    assert lines[-1] == "STATUS=stopped: outputs zeroed"
    wait_until(lambda: gone(api), 5, "the API process to exit")


def test_an_api_process_stopped_mid_move_delays_no_tick_nor_any_ping(tmp_path: Path) -> None:
    live = Service(tmp_path, watchdog_usec=400_000)
    try:
        live.wait_ready()
        api = live.api_pid()
        run_dir = live.start_move(move_time="2 s")
        os.kill(api, signal.SIGSTOP)
        try:
            stopped = time.monotonic()
            m = final_meta(run_dir)
            ended = time.monotonic()
        finally:
            os.kill(api, signal.SIGCONT)
        assert (m["status"], m["outputs_zeroed"]) == ("completed", True)
        # no tick waited for the stopped API process: a tick that had would be late by
        # the rest of the stop, seconds; a loaded machine's stalls are a tenth of that
        assert m["timing"]["lateness_max_s"] < 0.5
        # pings due every 0.2 s came from the loop process all along (generous margin)
        pings = live.notify.pings(stopped, ended)
        assert len(pings) >= (ended - stopped) / 0.2 - 3, pings
        assert live.wait_idle()["last"]["dir"] == str(run_dir)  # the API is back
        code = live.stop()
    finally:
        live.kill()
    assert code == 0, live.output()


def test_status_is_answered_while_the_loop_process_is_stopped(tmp_path: Path) -> None:
    live = Service(tmp_path, watchdog_usec=None)
    try:
        live.wait_ready()
        live.api_pid()  # serving
        os.kill(live.process.pid, signal.SIGSTOP)
        try:
            status = call(live.socket, {"op": "status"}, timeout=5)
        finally:
            os.kill(live.process.pid, signal.SIGCONT)
        assert (status["ok"], status["state"]) == (True, "idle")
        code = live.stop()
    finally:
        live.kill()
    assert code == 0, live.output()


def test_a_dead_api_process_aborts_the_move_zeroed_and_the_service_exits_1(
    tmp_path: Path,
) -> None:
    live = Service(tmp_path)
    try:
        live.wait_ready()
        api = live.api_pid()
        run_dir = live.start_move(move_time="3 s")
        live.wait_moving()
        os.kill(api, signal.SIGKILL)
        live.process.wait(20)
    finally:
        live.kill()
    assert live.process.returncode == 1, live.output()
    m = meta(run_dir)
    assert (m["status"], m["outputs_zeroed"]) == ("aborted", True)
    assert m["reason"] == "the API process ended: the service is stopping"
    assert "error: the API process ended unexpectedly" in live.output()[1]


def test_a_killed_loop_process_takes_the_api_process_with_it(tmp_path: Path) -> None:
    live = Service(tmp_path, watchdog_usec=None)
    try:
        live.wait_ready()
        api = live.api_pid()
        live.process.kill()
        live.process.wait(10)
        wait_until(lambda: gone(api), 5, "the API process to exit")
    finally:
        live.kill()


def test_abort_is_served_while_others_hold_every_ordinary_connection(tmp_path: Path) -> None:
    live = Service(tmp_path)
    held: list[socket.socket] = []
    try:
        live.wait_ready()
        live.api_pid()
        run_dir = live.start_move(move_time="3 s")
        for _ in range(16):  # MAX_CONNECTIONS, each mid-request
            sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
            sock.connect(str(live.socket))
            sock.sendall(b'{"op":"st')
            held.append(sock)
        time.sleep(0.3)
        assert live.call("abort") == {"ok": True, "aborting": True, "run_dir": str(run_dir)}
        m = final_meta(run_dir)
        assert (m["status"], m["reason"]) == ("aborted", "abort requested over the API")
        code = live.stop()
    finally:
        for sock in held:
            sock.close()
        live.kill()
    assert code == 0, live.output()
