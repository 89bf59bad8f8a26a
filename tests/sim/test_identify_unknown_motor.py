"""`prctl identify` with the prototype's shipped rig, unchanged, on a motor it does not know
(Table C.5's: about 5 times the torque per volt, 3 times the speed), pot noise 1 mV, in
virtual time (issue 27): the experiment completes inside the travel, the written rig's PID
moves land both joints within 2 counts at 8 set points, and its feedforward moves land where
a table from the plant's true values lands. `scripts/identify_unknown_motor.py` prints the
same figures for two more plants."""

from __future__ import annotations

import pytest

from prctl.config import RigConfig, load_rig
from prctl.identify.acceptance import (
    Identified,
    feedforward_moves,
    pid_moves,
    run_identify,
    value_errors,
    written_rig,
)
from prctl.records.reader import load_run
from prctl.replay import recorded_start
from prctl.tune.landing import LANDED_COUNTS

PLANT = "prototype-a"
pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def identified(tmp_path_factory: pytest.TempPathFactory) -> Identified:
    return run_identify("prototype", PLANT, tmp_path_factory.mktemp("unknown"))


@pytest.fixture(scope="module")
def found(identified: Identified) -> RigConfig:
    assert identified.returncode == 0, identified.stderr
    return written_rig(identified)


def test_the_experiment_completes_inside_the_travel(identified: Identified) -> None:
    assert identified.returncode == 0, identified.stderr
    (run_dir,) = (identified.written.parent / "runs").iterdir()
    record = load_run(run_dir)
    assert record.meta["status"] == "completed" and record.meta["outputs_zeroed"] is True
    rig = load_rig("prototype")
    start_pose = recorded_start(record)
    for axis, column in (("theta", "theta_rad"), ("xoa", "xoa_m")):
        low, high = getattr(rig, axis).travel
        start = getattr(start_pose, axis)
        joint = record.samples[column]
        # each joint kept well inside the room it had (40 % of it, and what it coasts)
        assert joint.max() - start < 0.6 * (high - start), axis
        assert start - joint.min() < 0.6 * (start - low), axis
    assert "Effective values, not physical" in identified.written.read_text()


def test_the_written_values_are_the_plants_effective_ones(found: RigConfig) -> None:
    errors = value_errors(load_rig("prototype"), PLANT, found)
    for axis in ("theta", "xoa"):
        assert abs(errors[axis]["J"]) < 0.10, errors
        for key in ("Tc", "Ts", "gear_ratio"):
            assert abs(errors[axis][key]) < 0.02, errors


def test_pid_moves_with_the_written_rig_land_within_two_counts(found: RigConfig) -> None:
    moves = pid_moves(found, PLANT)
    assert len(moves) >= 8
    assert all(m.status == "completed" for m in moves.values()), moves
    assert max(m.worst_counts for m in moves.values()) <= LANDED_COUNTS, moves


def test_feedforward_moves_land_where_the_true_table_does(found: RigConfig) -> None:
    moves = feedforward_moves(load_rig("prototype"), found, PLANT)
    for target, move in moves.items():
        assert move.difference <= 0.02, (target, move)
        if move.true_pu <= 0.02:
            assert move.found_pu <= 0.02, (target, move)
