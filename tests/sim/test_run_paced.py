"""`prctl run --pacing` on the simulator in virtual time: the choice, the refusals, the
board-paced record, and every fault ending a board-paced move as it ends a host-paced one."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tests.sim.faults import FAULT_ENDS, FaultEnd
from tests.sim.runs import meta, run_cli, samples
from tests.unit.cli import one_error_line

PACED = "sim://?pacing=board"
FAULT_AT_S = 1.0


def test_a_board_paced_move_records_one_row_per_period_on_the_board_clock(
    tmp_path: Path,
) -> None:
    result, run_dir = run_cli(tmp_path / "board", "--virtual-time", "--board", PACED)
    assert result.returncode == 0, result.stderr
    assert run_dir is not None
    m = meta(run_dir)
    assert m["pacing"]["used"] == "board" and m["pacing"]["requested"] == "auto"
    assert m["pacing"]["rate_hz"] == pytest.approx(100.0)
    assert m["pacing"]["polls"] > 0 and m["pacing"]["poll_lateness_max_s"] is not None
    assert "pacing: board (auto: the board can pace), 100 Hz set" in result.stdout
    s = samples(run_dir)
    ticks = m["timing"]["table_ticks"] + m["timing"]["settle_ticks"]
    assert m["timing"]["ticks"] == len(s["k"]) == ticks
    np.testing.assert_array_equal(s["k"], np.arange(ticks))
    np.testing.assert_allclose(s["t_s"], np.arange(ticks) * 0.01, atol=1e-12)
    assert np.all(s["lateness_s"] == 0.0) and m["timing"]["overruns"] == 0
    # the same move on the host's loop lands where the board-paced one did
    host, host_dir = run_cli(tmp_path / "host", "--virtual-time", "--board", "sim://")
    assert host.returncode == 0, host.stderr
    assert host_dir is not None
    h = meta(host_dir)
    assert h["pacing"] == {
        "used": "host",
        "requested": "auto",
        "why": h["pacing"]["why"],
    } and h["pacing"]["why"].startswith("the board cannot pace: ")
    assert "pacing: host (auto: the board cannot pace: " in host.stdout
    for axis in ("theta", "xoa"):
        assert abs(m["error_counts"][axis] - h["error_counts"][axis]) <= 0.1
    np.testing.assert_array_equal(s["ao0_v"], samples(host_dir)["ao0_v"])


def test_pacing_host_keeps_a_pacing_board_on_the_loop(tmp_path: Path) -> None:
    result, run_dir = run_cli(tmp_path, "--virtual-time", "--board", PACED, "--pacing", "host")
    assert result.returncode == 0, result.stderr
    assert run_dir is not None
    assert meta(run_dir)["pacing"] == {"used": "host", "requested": "host", "why": "--pacing host"}


@pytest.mark.parametrize(
    ("args", "why"),
    [
        (("--board", "sim://", "--pacing", "board"), "error: --pacing board: sim:// has no pacer"),
        (("--board", PACED, "--mode", "pid", "--pacing", "board"), "pid mode is host-paced only"),
        (("--pacing", "fast"), "unknown pacing 'fast'"),
    ],
)
def test_a_pacing_that_cannot_be_had_is_refused_before_anything_moves(
    tmp_path: Path, args: tuple[str, ...], why: str
) -> None:
    result, run_dir = run_cli(tmp_path, "--virtual-time", *args)
    assert result.returncode == 2
    assert why in one_error_line(result)
    assert run_dir is None and not list(tmp_path.glob("*/meta.json"))


@pytest.mark.parametrize("end", FAULT_ENDS, ids=lambda end: end.fault)
def test_a_fault_ends_a_board_paced_move_as_it_ends_a_host_paced_one(
    tmp_path: Path, end: FaultEnd
) -> None:
    board = f"{PACED}&fault={end.fault}&at={FAULT_AT_S}"
    result, run_dir = run_cli(tmp_path, "--virtual-time", "--board", board)
    assert result.returncode == 1, result.stderr
    assert run_dir is not None
    m = meta(run_dir)
    assert m["pacing"]["used"] == "board"
    assert m["status"] == end.status and m["reason"].startswith(end.reason), m["reason"]
    assert m["outputs_zeroed"] is end.zeroed
    s = samples(run_dir)
    assert len(s["t_s"]) == m["timing"]["ticks"] > 50
    # the rows run up to the fault (a trip comes once its check can tell), none long after
    assert FAULT_AT_S - 0.05 < s["t_s"][-1] < FAULT_AT_S + 1.0
    np.testing.assert_array_equal(s["k"], np.arange(len(s["k"])))


def test_a_survived_stall_of_a_poll_costs_no_row(tmp_path: Path) -> None:
    result, run_dir = run_cli(
        tmp_path, "--virtual-time", "--board", f"{PACED}&fault=stall&at={FAULT_AT_S}"
    )
    assert result.returncode == 0, result.stderr
    assert run_dir is not None
    m = meta(run_dir)
    assert m["timing"]["ticks"] == m["timing"]["table_ticks"] + m["timing"]["settle_ticks"]
    assert m["pacing"]["poll_lateness_max_s"] >= 0.015  # the stalled poll, recorded apart
