"""`prctl identify` with the prototype's shipped rig, unchanged, on motors it does not know
(issue 27), pot noise 1 mV, in virtual time: Table C.5's (about 5 times the torque per volt,
3 times the speed) and an invented swap (`tests/plants/swap-low-r.toml`: R 0.3 times,
gearing 3 times). The experiment completes inside the travel, the written values are the plant's
effective ones, the written rig's PID moves land both joints within 2 counts at 8 set
points, and its feedforward moves land where a table from the plant's true values lands.
`scripts/identify_unknown_motor.py` prints the same figures, for one more plant too."""

from __future__ import annotations

from pathlib import Path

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

SWAP = str(Path(__file__).parents[1] / "plants" / "swap-low-r.toml")
#: per plant, at how many set points a table from its true values lands within 2 %
LANDED_TRUE = {"prototype-a": 0, SWAP: 10}
pytestmark = pytest.mark.slow


@pytest.fixture(scope="module", params=list(LANDED_TRUE), ids=["prototype-a", "swap-low-r"])
def plant(request: pytest.FixtureRequest) -> str:
    return str(request.param)


@pytest.fixture(scope="module")
def identified(plant: str, tmp_path_factory: pytest.TempPathFactory) -> Identified:
    return run_identify("prototype", plant, tmp_path_factory.mktemp("unknown"))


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


def test_the_written_values_are_the_plants_effective_ones(plant: str, found: RigConfig) -> None:
    errors = value_errors(load_rig("prototype"), plant, found)
    for axis in ("theta", "xoa"):
        assert abs(errors[axis]["J"]) < 0.10, errors
        for key in ("Tc", "Ts", "gear_ratio"):
            assert abs(errors[axis][key]) < 0.02, errors


def test_pid_moves_with_the_written_rig_land_within_two_counts(
    plant: str, found: RigConfig
) -> None:
    moves = pid_moves(found, plant)
    assert len(moves) >= 8
    assert all(m.status == "completed" for m in moves.values()), moves
    assert max(m.worst_counts for m in moves.values()) <= LANDED_COUNTS, moves


def test_feedforward_moves_land_where_the_true_table_does(plant: str, found: RigConfig) -> None:
    moves = feedforward_moves(load_rig("prototype"), found, plant)
    landed = {target: move for target, move in moves.items() if move.true_pu <= 0.02}
    # Table C.5's motor: no table lands (its break-away pulse leaves the shafts stuck at
    # this gearing, docs/design.md §5); the swap's at all but one
    assert len(landed) == LANDED_TRUE[plant], moves
    for target, move in landed.items():
        assert move.found_pu <= 0.02 and move.difference <= 0.02, (target, move)
