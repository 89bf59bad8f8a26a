"""`prctl serve` under a test acting as systemd: READY, watchdog pings, STATUS, STOPPING."""

from __future__ import annotations

import signal
import time
from pathlib import Path

import numpy as np
import pytest

from tests.service.live import Service, wait_until
from tests.sim.runs import meta, samples
from tests.unit.cli import one_error_line, prctl

#: multi-process: the service under systemd's protocol
pytestmark = pytest.mark.slow

#: WATCHDOG_USEC of the shared service (conftest): pings are due every 0.5 s
INTERVAL_S = 0.5


def assert_regular(pings: list[float], least: int) -> None:
    assert len(pings) >= least, pings
    gaps = np.diff(pings)
    # due every interval, timed here as they arrive: a ping received late by a loaded
    # machine makes its gap longer and the next one shorter; one missed or sent twice
    # still shows (a gap of twice the interval, or of nothing)
    assert np.all(gaps > INTERVAL_S - 0.15), gaps
    assert np.all(gaps < INTERVAL_S + 0.25), gaps


def test_ready_then_regular_pings_while_idle_and_during_a_move(service: Service) -> None:
    ready = service.wait_ready()
    assert any(
        line.startswith("STATUS=idle: board sim:// open") for _, line in service.notify.lines()
    )
    idle_from = max(ready, time.monotonic())
    time.sleep(4 * INTERVAL_S)
    assert_regular(service.notify.pings(idle_from, time.monotonic()), least=3)

    # long enough to outlast two intervals even when a loaded machine answers the move
    # request late (the window below starts at the reply)
    run_dir = service.start_move(move_time="3 s")
    moving_from = time.monotonic()
    service.wait_idle()
    moving_until = time.monotonic()
    assert moving_until - moving_from > 2 * INTERVAL_S
    # the pings around the move: the last idle one, those from the loop, the next idle
    time.sleep(INTERVAL_S + 0.1)
    pings = service.notify.pings(moving_from - INTERVAL_S, moving_until + INTERVAL_S)
    assert_regular(pings, least=4)
    lines = [line for _, line in service.notify.lines(moving_from - INTERVAL_S)]
    label = "x 0.1378 in (3.500 mm), y 0.1378 in (3.500 mm)"
    assert f"STATUS=moving to {label}: {run_dir}" in lines
    assert any(
        line.startswith("STATUS=idle; last move completed, error x") and str(run_dir) in line
        for line in lines
    ), lines


def test_sigterm_mid_move_aborts_it_keeps_the_record_and_exits_0(tmp_path: Path) -> None:
    live = Service(tmp_path)
    try:
        live.wait_ready()
        run_dir = live.start_move(move_time="3 s")
        time.sleep(0.5)
        signalled = time.monotonic()
        code = live.stop(signal.SIGTERM)
    finally:
        live.kill()
    assert code == 0, live.output()
    # the watchdog's pings go on until the end, and one may come first
    lines = [line for _, line in live.notify.lines(signalled) if line != "WATCHDOG=1"]
    assert lines[:2] == [
        "STOPPING=1",
        "STATUS=stopping (SIGTERM): aborting any move, zeroing the outputs",
    ]
    assert lines[-1] == "STATUS=stopped: outputs zeroed"
    m = meta(run_dir)
    assert m["status"] == "aborted"
    assert m["reason"] == "SIGTERM received: the service is stopping"
    assert m["outputs_zeroed"] is True
    s = samples(run_dir)
    # stopped mid-move, after most of the 0.5 s the test waited from the move's reply
    # (sent just before tick 0; skipped periods have no row, so time, not rows)
    assert 0.3 < s["t_s"][-1] and len(s["t_s"]) < m["timing"]["table_ticks"]
    assert "stopped: outputs zeroed" in live.output()[1]


def test_sigterm_when_idle_exits_0_and_removes_its_socket(tmp_path: Path) -> None:
    live = Service(tmp_path, watchdog_usec=None)
    try:
        live.wait_ready()
        wait_until(live.socket.exists, 5, "the socket")
        assert live.call("status")["state"] == "idle"
        code = live.stop(signal.SIGTERM)
    finally:
        live.kill()
    assert code == 0, live.output()
    assert not live.socket.exists()
    assert "WATCHDOG=1" not in [line for _, line in live.notify.lines()]  # none asked for


@pytest.mark.parametrize(
    ("args", "names"),
    [
        (("--board", "sim://?fault=melt"), "unknown fault"),
        # refused as `prctl run --board ""` is, not taken for the rig's board
        (("--board", ""), "board URL '' has no scheme"),
        (("--rt-priority", "0"), "--rt-priority"),
        (("--socket", "{tmp}/not-a-socket"), "exists and is not a socket"),
        (("--socket", "/proc/prctl/api.sock"), "cannot create /proc/prctl"),
    ],
)
def test_bad_options_exit_2_before_anything_is_served(
    tmp_path: Path, args: tuple[str, ...], names: str
) -> None:
    (tmp_path / "not-a-socket").write_text("precious")
    given = [arg.format(tmp=tmp_path) for arg in args]
    result = prctl("serve", "--rig", "prototype", "--socket", tmp_path / "api.sock", *given)
    assert result.returncode == 2, result.stderr
    assert names in one_error_line(result)
    assert (tmp_path / "not-a-socket").read_text() == "precious"
