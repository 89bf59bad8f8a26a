"""A host stopped for 150 ms mid-move, in real time: the board keeps the time, the host
loop cannot. Also SIGINT mid-move in board pacing (issue 23's "done when")."""

from __future__ import annotations

import signal
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from tests.sim.runs import LiveRun, meta, run_cli, samples

PACED = ("--board", "sim://?pacing=board", "--pacing", "board", "--rt-priority", "10")
HOST = ("--board", "sim://", "--pacing", "host", "--rt-priority", "10")
STALL_S = 0.15
#: into the 3.6 s move, well past its start on a loaded machine
STALL_AT_S = 1.0

pytestmark = pytest.mark.slow


def stalled_run(runs: Path, *args: str) -> tuple[int, str, Path]:
    """`prctl run` in real time, SIGSTOPped for `STALL_S` mid-move, then let go on."""
    run = LiveRun(runs, *args)
    run_dir = run.wait_for_loop()
    time.sleep(STALL_AT_S)
    run.signal(signal.SIGSTOP)
    time.sleep(STALL_S)
    run.signal(signal.SIGCONT)
    code, out, err = run.finish(timeout=60)
    assert "Traceback" not in err, err
    return code, out, run_dir


def complete(m: dict[str, Any], s: dict[str, Any]) -> None:
    ticks = m["timing"]["table_ticks"] + m["timing"]["settle_ticks"]
    np.testing.assert_array_equal(s["k"], np.arange(ticks))


def test_a_stalled_host_changes_nothing_in_a_board_paced_move(tmp_path: Path) -> None:
    code, out, run_dir = stalled_run(tmp_path / "stalled", *PACED)
    assert code == 0, out
    m, s = meta(run_dir), samples(run_dir)
    assert m["status"] == "completed" and m["outputs_zeroed"] is True
    complete(m, s)
    # the host saw its stall, as poll lateness only (less the part of a 10 ms poll period
    # already gone when the stop came)
    assert m["pacing"]["poll_lateness_max_s"] >= STALL_S - 0.02
    assert m["timing"]["overruns"] == 0
    # the same move unstalled (in virtual time: the board's clock is all that counts)
    calm, calm_dir = run_cli(tmp_path / "calm", "--virtual-time", *PACED[:4])
    assert calm.returncode == 0, calm.stderr
    assert calm_dir is not None
    c = samples(calm_dir)
    for column in ("ao0_v", "ao1_v", "t_s"):
        np.testing.assert_array_equal(s[column], c[column])
    calm_counts = meta(calm_dir)["error_counts"]
    for axis in ("theta", "xoa"):
        assert abs(m["error_counts"][axis] - calm_counts[axis]) <= 0.1


def test_the_same_stall_aborts_a_host_paced_move_and_says_so(tmp_path: Path) -> None:
    code, out, run_dir = stalled_run(tmp_path, *HOST)
    m, s = meta(run_dir), samples(run_dir)
    assert code == 1, out
    assert m["status"] == "aborted" and m["outputs_zeroed"] is True
    assert m["pacing"]["used"] == "host"
    # the record shows the stall: the D/A held its sample for the whole gap, then the abort
    assert m["reason"].startswith("no tick ran for "), m["reason"]
    gap_ms = float(m["reason"].removeprefix("no tick ran for ").split(" ms")[0])
    assert gap_ms >= STALL_S * 1e3 - 10
    assert m["timing"]["lateness_max_s"] >= STALL_S - 0.02
    assert len(s["k"]) < m["timing"]["table_ticks"]


def test_sigint_stops_a_board_paced_move_with_its_record(tmp_path: Path) -> None:
    run = LiveRun(tmp_path, *PACED)
    run_dir = run.wait_for_loop()
    time.sleep(STALL_AT_S)
    run.signal(signal.SIGINT)
    code, out, err = run.finish(timeout=60)
    assert code == 130, out + err
    m, s = meta(run_dir), samples(run_dir)
    assert m["status"] == "aborted" and m["reason"] == "SIGINT received"
    assert m["outputs_zeroed"] is True
    np.testing.assert_array_equal(s["k"], np.arange(len(s["k"])))
    assert 0 < len(s["k"]) < m["timing"]["table_ticks"]
