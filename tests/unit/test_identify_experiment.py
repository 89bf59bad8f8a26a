"""The experiment on the move's runner (the simulated board, virtual time): it plays the
excitation tick for tick and records it as a run of kind `identify`; a move says `move`."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from prctl.boards.registry import open_board
from prctl.clock import VirtualClock
from prctl.config import load_rig
from prctl.errors import SafetyError
from prctl.identify.excitation import breakaway_dac, design
from prctl.identify.experiment import must_move, run_experiment
from prctl.plan.moveplan import home_pose
from prctl.records.reader import load_run
from prctl.replay import recorded_start
from prctl.runner import MoveOptions, RunResult, Target, run_move
from prctl.runner.control import Schedule
from prctl.runner.safety import FROZEN_TICKS, SafetyMonitor

IN = 0.0254


@pytest.fixture(scope="module")
def experiment(tmp_path_factory: pytest.TempPathFactory) -> RunResult:
    rig = load_rig("prototype")
    clock = VirtualClock()
    board = open_board("sim://", rig, clock)
    try:
        runs = tmp_path_factory.mktemp("runs")
        return run_experiment(rig, board, clock, ("xoa",), MoveOptions(runs_dir=runs))
    finally:
        board.close()


def test_the_excitation_is_played_tick_for_tick(experiment: RunResult) -> None:
    assert experiment.status == "completed" and experiment.exit_code == 0
    rig = load_rig("prototype")
    record = load_run(experiment.run_dir)
    excitation = design(rig, recorded_start(record), ("xoa",))
    played = record.samples["ao1_v"][: excitation.ticks]
    assert np.allclose(played, excitation.dac_xoa, atol=1e-12)
    assert np.all(record.samples["ao0_v"][np.isfinite(record.samples["ao0_v"])] == 0.0)
    # the settle follows at 0 V, as after a move
    assert np.all(record.samples["ao1_v"][excitation.ticks :] == 0.0)


def test_the_record_is_of_kind_identify_with_its_segments(experiment: RunResult) -> None:
    meta = json.loads((experiment.run_dir / "meta.json").read_text())
    assert meta["kind"] == "identify"
    (segment,) = meta["identify"]["segments"]
    assert segment["axis"] == "xoa" and segment["start"] == 0
    assert meta["outputs_zeroed"] is True
    # the table's planned joints are the config model's: on its own plant it follows them
    record = load_run(experiment.run_dir)
    measured, planned = record.samples["xoa_m"], record.table["xoa_m"]
    lsb = 10 / 4096 * 0.0655 * IN
    assert np.abs(measured[: planned.size] - planned).max() < 2 * lsb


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


def test_frozen_pots_stop_it_only_where_the_shaft_must_move() -> None:
    rig = load_rig("prototype")
    excitation = design(rig, home_pose(rig), ("theta",))
    mask = must_move(rig, excitation)
    dac = np.abs(excitation.dac_theta)
    # only after a quarter second beyond twice the break-away volts: the fast hold and
    # the square wave, never a ramp, the slow holds or a rest
    assert any(mask)
    for tick in np.flatnonzero(mask):
        assert np.all(dac[tick - FROZEN_TICKS + 1 : tick + 1] >= 2 * breakaway_dac(rig, "theta"))
    ticks = excitation.ticks
    zeros = [0.0] * ticks
    schedule = Schedule(zeros, [0.085] * ticks, zeros, zeros, zeros, zeros, ticks)
    first = int(np.flatnonzero(mask)[0])
    monitor = SafetyMonitor(rig, schedule, mask)
    with pytest.raises(SafetyError, match="an axis was driven well past break-away"):
        for k in range(first - FROZEN_TICKS, first + 1):
            monitor.check(k, k * 0.01, 0.0, 0.0, 0.0, 0.085)
    # the same frozen readings before it pass
    calm = SafetyMonitor(rig, schedule, mask)
    for k in range(first):
        calm.check(k, k * 0.01, 0.0, 0.0, 0.0, 0.085)
