"""The experiment on the move's runner (the simulated board, virtual time): the law decides
each tick's command on the readings, the record is a run of kind `identify` with what the
law played, frozen pots stop it only where the law says the shaft must move, and a motor
that never moves stops it with one line; a move says `move`."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from prctl.boards.registry import open_board
from prctl.clock import VirtualClock
from prctl.config import load_rig
from prctl.errors import SafetyError
from prctl.identify.experiment import run_experiment
from prctl.records.reader import load_run
from prctl.runner import MoveOptions, RunResult, Target, run_move
from prctl.runner.control import Schedule
from prctl.runner.safety import FROZEN_TICKS, SafetyMonitor

IN = 0.0254


def experiment(url: str, runs: Path) -> RunResult:
    rig = load_rig("prototype")
    clock = VirtualClock()
    board = open_board(url, rig, clock)
    try:
        return run_experiment(rig, board, clock, ("xoa",), MoveOptions(runs_dir=runs))
    finally:
        board.close()


@pytest.fixture(scope="module")
def played(tmp_path_factory: pytest.TempPathFactory) -> RunResult:
    return experiment("sim://", tmp_path_factory.mktemp("runs"))


def test_the_record_is_of_kind_identify_with_what_was_played(played: RunResult) -> None:
    assert played.status == "completed" and played.exit_code == 0
    meta = json.loads((played.run_dir / "meta.json").read_text())
    assert meta["kind"] == "identify" and meta["outputs_zeroed"] is True
    (segment,) = meta["identify"]["segments"]
    stretches = meta["identify"]["stretches"]
    assert segment == {"axis": "xoa", "start": 0, "stop": stretches[-1]["stop"]}
    assert [s["direction"] for s in stretches] == [1.0, -1.0, -1.0, 1.0]
    samples = load_run(played.run_dir).samples
    # it ended the tick the law was done (that tick at 0 V), not at the frame's end;
    # theta stayed at 0 V
    assert samples["ao1_v"].size == segment["stop"] + 1 < record_frame(played)
    assert samples["ao1_v"][-1] == 0.0
    assert np.all(samples["ao0_v"] == 0.0)
    for stretch in stretches:
        ramp = np.abs(samples["ao1_v"][stretch["start"] : stretch["ramp_stop"]])
        assert ramp[-1] == pytest.approx(stretch["breakaway_dac_v"])
        hold = samples["ao1_v"][stretch["ramp_stop"]]
        assert abs(hold) == pytest.approx(stretch["holds_dac_v"][0])


def record_frame(played: RunResult) -> int:
    return int(load_run(played.run_dir).table["xoa_m"].size)


def test_the_frame_holds_the_start_pose(played: RunResult) -> None:
    record = load_run(played.run_dir)
    planned = record.table["xoa_m"]
    assert np.ptp(planned) == 0.0 and planned[0] == record.meta["start"]["xoa_m"]


def test_a_motor_that_never_moves_stops_it_in_one_line(tmp_path: Path) -> None:
    plant = tmp_path / "seized.toml"
    plant.write_text('[xoa.motor]\nTc = "20 ozf*in"\nTs = "30 ozf*in"\n')
    result = experiment(f"sim://?plant={plant}", tmp_path / "runs")
    assert result.status == "aborted" and result.exit_code == 1
    assert result.reason == (
        "xoa did not move with its D/A at +5.00 V (the D/A's limit): its motor is stuck, "
        "unpowered or disconnected"
    )
    meta = json.loads((result.run_dir / "meta.json").read_text())
    assert meta["outputs_zeroed"] is True and meta["identify"]["segments"] == []


def test_a_move_is_of_kind_move(tmp_path: Path) -> None:
    rig = load_rig("prototype")
    clock = VirtualClock()
    board = open_board("sim://", rig, clock)
    try:
        target = Target(0.1378 * IN, 0.1378 * IN)
        result = run_move(rig, board, clock, target, MoveOptions(runs_dir=tmp_path))
    finally:
        board.close()
    assert json.loads((result.run_dir / "meta.json").read_text())["kind"] == "move"


def test_frozen_pots_stop_it_only_where_the_law_says_the_shaft_must_move() -> None:
    rig = load_rig("prototype")
    ticks = 200
    zeros = [0.0] * ticks
    schedule = Schedule(zeros, [0.085] * ticks, zeros, zeros, zeros, zeros, ticks)
    driven_from = 100

    def must_move(k: int) -> bool:
        return k >= driven_from

    monitor = SafetyMonitor(rig, schedule, must_move)
    for k in range(driven_from):
        monitor.check(k, k * 0.01, 0.0, 0.0, 0.0, 0.085)
    with pytest.raises(SafetyError, match="an axis was driven well past break-away"):
        monitor.check(driven_from, driven_from * 0.01, 0.0, 0.0, 0.0, 0.085)
    assert driven_from > FROZEN_TICKS
