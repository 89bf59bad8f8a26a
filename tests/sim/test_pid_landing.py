"""`--mode pid` with gains from each plant's model lands every set point within 2 A/D
counts (issue 17), on the simulated board with 1 mV of pot noise, fixed seeds, in
virtual time; and the shipped gains still land the thesis's move on the shipped rig."""

from __future__ import annotations

import pytest

from prctl.config import load_rig
from prctl.tune.landing import LANDED_COUNTS, PLANTS, TARGETS, land, model_tuned

#: many whole moves
pytestmark = pytest.mark.slow


@pytest.mark.parametrize("plant", sorted(PLANTS))
def test_gains_from_the_plants_model_land_every_set_point_within_two_counts(plant: str) -> None:
    rig = model_tuned(plant)
    url = f"sim://?plant={plant}&noise=0.001&seed=1"
    targets = TARGETS[PLANTS[plant]]
    assert len(targets) >= 8
    moves = {target: land(rig, url, target) for target in targets}
    missed = {t: m for t, m in moves.items() if m.stuck}
    assert not missed, missed
    assert all(m.worst_counts <= LANDED_COUNTS for m in moves.values())


def test_the_shipped_gains_land_the_thesis_move_on_the_shipped_rig() -> None:
    rig = load_rig("prototype")
    landing = land(rig, "sim://", (0.1378, 0.1378))
    assert landing.status == "completed" and landing.settle == "landed"
    # as before the filtered derivative and the friction compensation: within half a
    # per cent of the picture point and a count of each pot
    assert landing.worst_pu < 0.005
    assert landing.worst_counts < 1.0


def test_the_shipped_gains_stick_slip_on_a_motor_they_were_not_tuned_for() -> None:
    # the failure issue 17 starts from, so that the test above is not vacuous
    rig = load_rig("prototype")
    url = "sim://?plant=prototype-a&noise=0.001&seed=1"
    moves = [land(rig, url, target) for target in TARGETS["prototype"]]
    assert any(m.stuck for m in moves)
    # and the record says the settle ran out rather than landed
    assert all(m.settle == "time_limit" for m in moves if m.stuck)
