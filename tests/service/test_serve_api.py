"""The live service's API: moves recorded, one at a time, aborts zeroing, garbage shrugged off."""

from __future__ import annotations

import json
import socket
import time

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.service.live import Service, wait_until
from tests.sim.runs import meta, samples

#: multi-process: real-time moves through a running service
pytestmark = pytest.mark.slow

INCH = 0.0254
#: one A/D count of the rig's 12-bit +-5 V inputs
LSB_V = 10 / 4096


def test_a_move_runs_alone_and_is_recorded(service: Service) -> None:
    run_dir = service.start_move()
    busy = service.call("move", x="0.1", y="0.1")
    assert busy["ok"] is False and busy["error"] == "busy"
    assert str(run_dir) in busy["message"]
    assert service.call("zero")["error"] == "busy"
    status = service.call("status")
    assert status["state"] == "moving"
    move = status["move"]
    assert move["run_dir"] == str(run_dir)
    assert move["target"] == {
        "x_m": pytest.approx(0.1378 * INCH),
        "y_m": pytest.approx(0.1378 * INCH),
    }
    progress = move["progress"]
    assert progress["stage"] in ("move", "settle")
    assert 0 <= progress["tick"] < progress["ticks"] == 101 + 20
    assert set(progress) >= {"t_s", "theta_rad", "xoa_m", "ao0_v", "ao1_v", "lateness_max_s"}

    last = service.wait_idle()["last"]
    m = meta(run_dir)
    assert m["status"] == "completed" and m["outputs_zeroed"] is True
    assert last["dir"] == str(run_dir)
    assert (last["status"], last["exit_code"], last["outputs_zeroed"]) == ("completed", 0, True)
    assert last["error_pu"] == m["error_pu"]
    assert last["summary"][0] == "completed"
    # a real-time move: every planned tick ran or, a period late, was skipped (counted)
    assert len(samples(run_dir)["t_s"]) == m["timing"]["ticks"]
    assert m["timing"]["ticks"] + m["timing"]["skipped_periods"] == 121
    (record,) = service.call("runs", limit=1)["runs"]
    assert record["dir"] == str(run_dir)
    assert (record["status"], record["target"]) == ("completed", m["target"])
    assert record["error_pu"] == m["error_pu"]


def test_abort_mid_move_stops_it_and_zeroes_the_outputs(service: Service) -> None:
    run_dir = service.start_move(move_time="2 s")
    time.sleep(0.5)
    reply = service.call("abort")
    assert reply == {"ok": True, "aborting": True, "run_dir": str(run_dir)}
    idle_from = time.monotonic()
    last = service.wait_idle(timeout=10)["last"]
    assert (last["dir"], last["status"], last["exit_code"]) == (str(run_dir), "aborted", 1)
    m = meta(run_dir)
    assert m["status"] == "aborted" and m["reason"] == "abort requested over the API"
    assert m["outputs_zeroed"] is True
    s = samples(run_dir)
    # stopped mid-move, after most of the 0.5 s the test waited from the move's reply
    # (sent just before tick 0; skipped periods have no row, so time, not rows)
    assert 0.3 < s["t_s"][-1] and len(s["t_s"]) < m["timing"]["table_ticks"]
    assert np.abs(s["ao0_v"][-5:]).max() > 0.1  # it was driving when it stopped

    # The D/A loop-back channels, read by the idle service after the move: 0 V.
    def read_after_the_move() -> bool:
        inputs = service.call("status")["inputs"]
        return inputs is not None and time.monotonic() - inputs["age_s"] > idle_from

    wait_until(read_after_the_move, 2, "an idle read of the board")
    ai = service.call("status")["inputs"]["ai_v"]
    assert abs(ai[0]) < LSB_V and abs(ai[2]) < LSB_V
    assert service.call("abort") == {
        "ok": False,
        "error": "idle",
        "message": "no move is running; nothing to abort",
    }


@pytest.mark.parametrize(
    ("fields", "message"),
    [
        ({"y": "2"}, "out of reach"),
        ({"x": "1 s"}, "x: '1 s' has the wrong dimension"),
        ({"x": "u/0"}, "x: cannot read"),
        ({"x": "9**9**9 in"}, "x: cannot read '9**9**9 in' as a quantity: '**' after the number"),
        ({"move_time": "100 s"}, "move_time: '100 s' is outside"),
        ({"move_time": "0.015 s"}, "not a whole number"),
        ({"mode": "bang-bang"}, "mode"),
    ],
)
def test_bad_moves_are_refused_and_nothing_moves(
    service: Service, fields: dict[str, str], message: str
) -> None:
    service.wait_idle()
    before = sorted(service.runs.iterdir()) if service.runs.exists() else []
    reply = service.call("move", **({"x": "0.1378", "y": "0.1378"} | fields))
    assert reply["ok"] is False and reply["error"] == "bad-request", reply
    assert message in reply["message"]
    assert "\n" not in reply["message"]
    assert (sorted(service.runs.iterdir()) if service.runs.exists() else []) == before
    assert service.call("status")["state"] == "idle"


def test_zero_when_idle(service: Service) -> None:
    service.wait_idle()
    assert service.call("zero") == {"ok": True, "zeroed": True}


def exchange(path: str, data: bytes) -> list[dict[str, object]]:
    with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as sock:
        sock.settimeout(10)
        sock.connect(path)
        sock.sendall(data + b"\n")
        buffer = b""
        while buffer.count(b"\n") < data.count(b"\n") + 1:
            chunk = sock.recv(65536)
            if not chunk:
                break
            buffer += chunk
    return [json.loads(line) for line in buffer.splitlines()]


VALUES = st.one_of(
    st.none(), st.booleans(), st.integers(-(10**6), 10**6), st.floats(), st.text(max_size=70)
)
# Every op but abort, which would (rightly) stop the move.
REQUESTS = st.builds(
    lambda op, fields: json.dumps({"op": op, **fields}).encode(),
    st.sampled_from(["move", "status", "zero", "runs", "fly", ""]),
    st.dictionaries(
        st.sampled_from(["x", "y", "mode", "move_time", "limit", "op", "junk"]), VALUES, max_size=5
    ),
)
GARBAGE = st.one_of(st.binary(max_size=2000), REQUESTS, st.lists(REQUESTS).map(b"\n".join))


def test_garbage_during_a_move_neither_kills_the_service_nor_disturbs_the_move(
    service: Service,
) -> None:
    service.wait_idle()
    run_dir = service.start_move(move_time="3.6 s")  # the rig's own, TRQJOHN.C's
    path = str(service.socket)
    sent = 0

    @settings(max_examples=200, database=None)
    @given(GARBAGE)
    def hammer(garbage: bytes) -> None:
        nonlocal sent
        if b'"abort"' in garbage:
            return
        for reply in exchange(path, garbage):
            assert isinstance(reply["ok"], bool)
            if reply["ok"] is False:
                assert reply["error"] in ("bad-request", "busy", "too-large"), reply
        sent += 1

    hammer()
    status = service.call("status")
    assert status["state"] == "moving" and status["move"]["run_dir"] == str(run_dir)
    assert sent > 100
    last = service.wait_idle()["last"]
    assert (last["dir"], last["status"]) == (str(run_dir), "completed")
    # Every period of the table and the settle, on time or (on a machine whose other
    # real-time work preempts the loop) skipped: the timing itself is bench_service's.
    timing = meta(run_dir)["timing"]
    assert timing["ticks"] + timing["skipped_periods"] == 361 + 20
