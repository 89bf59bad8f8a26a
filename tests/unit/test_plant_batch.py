"""The batched plant lands every move where the same move run alone lands.

`prctl.plant.batch` re-writes the single-move plant's arithmetic over arrays of moves;
each batched move is held equal, tick by tick, to `simulate_dac` of that move alone
within 1e-9 of its axis's travel, on set points that land, that stick at break-away and
that stick part-way, on a plant with winding inductance, and on a batch whose moves each
have their own (perturbed) motors.
"""

from __future__ import annotations

import numpy as np
import pytest

from prctl.config import RigConfig, load_rig, with_plant
from prctl.plan.moveplan import home_pose, plan_table
from prctl.plan.planner import Pose
from prctl.plant.batch import BatchPlant, play_dac
from prctl.plant.playback import simulate_dac

INCH = 0.0254
SETTLE = 100
PROTOTYPE_POINTS = [
    (0.1378, 0.1378),
    (0.2, -0.1),
    (-0.15, 0.25),
    (0.05, -0.3),
    (0.3, 0.05),
    (0.01, 0.01),
]
MODEL_POINTS = [(1.0, 1.0), (-1.0, 2.0), (0.5, -2.5)]


def _tables(rig: RigConfig, points: list[tuple[float, float]]) -> tuple[np.ndarray, np.ndarray]:
    start = home_pose(rig)
    tables = [plan_table(rig, start, x * INCH, y * INCH) for x, y in points]
    gain = rig.daq.amp_gain
    return (
        np.array([t.theta.u / gain for t in tables]),
        np.array([t.xoa.u / gain for t in tables]),
    )


def _assert_batch_equals_single(
    rig: RigConfig, plants: list[RigConfig], dac_theta: np.ndarray, dac_xoa: np.ndarray
) -> list[float]:
    """Returns each move's final theta travel (rad), for the callers' own checks."""
    start = home_pose(rig)
    batch = play_dac(plants, [start] * len(plants), dac_theta, dac_xoa, settle_ticks=SETTLE)
    theta_span = rig.theta.travel[1] - rig.theta.travel[0]
    xoa_span = rig.xoa.travel[1] - rig.xoa.travel[0]
    travels = []
    for m, plant in enumerate(plants):
        alone = simulate_dac(plant, start, dac_theta[m], dac_xoa[m], settle_ticks=SETTLE)
        assert np.max(np.abs(batch.theta[m] - alone.theta)) <= 1e-9 * theta_span, m
        assert np.max(np.abs(batch.xoa[m] - alone.xoa)) <= 1e-9 * xoa_span, m
        travels.append(float(alone.theta[-1] - start.theta))
    return travels


def test_batched_moves_equal_single_moves_on_the_printed_table_plant() -> None:
    # the table from TRQJOHN.C's motors on the printed-table plant sticks at some set
    # points (stiction decided per move and per step) and lands at others
    rig = load_rig("prototype")
    plant = with_plant(rig, "prototype-tables")
    dac_theta, dac_xoa = _tables(rig, PROTOTYPE_POINTS)
    _assert_batch_equals_single(rig, [plant] * len(PROTOTYPE_POINTS), dac_theta, dac_xoa)


def test_batched_moves_equal_single_moves_with_winding_inductance() -> None:
    rig = load_rig("model")
    dac_theta, dac_xoa = _tables(rig, MODEL_POINTS)
    _assert_batch_equals_single(rig, [rig] * len(MODEL_POINTS), dac_theta, dac_xoa)


def test_each_batched_move_may_have_its_own_plant() -> None:
    rig = load_rig("prototype")
    dac_theta, dac_xoa = _tables(rig, [(0.1378, 0.1378)] * 5)
    plants = []
    for scale in (0.9, 0.97, 1.0, 1.03, 1.1):
        motor = rig.theta.motor
        perturbed = motor.model_copy(update={"Tc": motor.Tc * scale, "Ts": motor.Ts * scale})
        plants.append(
            rig.model_copy(update={"theta": rig.theta.model_copy(update={"motor": perturbed})})
        )
    travels = _assert_batch_equals_single(rig, plants, dac_theta, dac_xoa)
    # the friction decides where each lands, and whether theta breaks free at all
    assert 0.0 in travels and len({round(t, 9) for t in travels}) >= 4


def test_a_stuck_move_beside_sliding_ones_stays_stuck() -> None:
    # a table too weak to break theta free (a tenth of it) beside the full one
    rig = load_rig("prototype")
    dac_theta, dac_xoa = _tables(rig, [(0.1378, 0.1378)] * 2)
    dac_theta[1] *= 0.1
    dac_xoa[1] *= 0.1
    travels = _assert_batch_equals_single(rig, [rig, rig], dac_theta, dac_xoa)
    assert travels[1] == 0.0 != travels[0]


def test_plants_of_one_batch_must_share_how_their_current_is_modelled() -> None:
    prototype = load_rig("prototype")
    with_l = with_plant(prototype, "prototype-a")
    with pytest.raises(ValueError, match="L"):
        BatchPlant([prototype, with_l], [Pose(0.0, prototype.geometry.xoa_home)] * 2)
