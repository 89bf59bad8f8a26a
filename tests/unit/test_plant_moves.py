"""Whole planned moves played through the plant (docs/design.md §5, §6, §7)."""

from __future__ import annotations

import functools

import numpy as np
import pytest

from prctl.config import RigConfig, load_rig, with_plant
from prctl.plan.inverse_model import CommandTable
from prctl.plan.moveplan import home_pose, plan_table
from prctl.plan.planner import tip
from prctl.plant import SimRun, simulate_dac

INCH = 0.0254
SETTLE_TICKS = 100


@functools.cache
def rig(name: str) -> RigConfig:
    return load_rig(name)


def table_for(name: str, x_in: float, y_in: float) -> CommandTable:
    return plan_table(rig(name), home_pose(rig(name)), x_in * INCH, y_in * INCH)


def play(plant: RigConfig, table: CommandTable, step: float = 0.0006) -> SimRun:
    return simulate_dac(
        plant,
        home_pose(plant),
        table.theta.dac,
        table.xoa.dac,
        settle_ticks=SETTLE_TICKS,
        step=step,
    )


def error_per_unit(rig: RigConfig, run: SimRun, x: float, y: float) -> tuple[float, float]:
    """docs/design.md §7 step 6: how far the picture point lands from the camera, per unit."""
    tip_x, tip_y = tip(rig.geometry, run.final.theta, run.final.xoa)
    return (
        (x - (rig.geometry.x_camera - float(tip_x))) / x,
        (y - (-float(tip_y))) / y,
    )


@pytest.mark.parametrize(("name", "x_in", "y_in"), [("prototype", 0.1378, 0.1378), ("model", 1, 1)])
def test_the_thesis_set_point_lands_within_two_percent_on_a_perfect_model(
    name: str, x_in: float, y_in: float
) -> None:
    run = play(rig(name), table_for(name, x_in, y_in))
    err_x, err_y = error_per_unit(rig(name), run, x_in * INCH, y_in * INCH)
    assert abs(err_x) < 0.02
    assert abs(err_y) < 0.02


def test_against_the_printed_prototype_motors_the_rotation_overshoots_by_a_third() -> None:
    table = table_for("prototype", 0.1378, 0.1378)
    run = play(with_plant(rig("prototype"), "prototype-tables"), table)
    _, err_y = error_per_unit(rig("prototype"), run, 0.1378 * INCH, 0.1378 * INCH)
    planned = table.trajectory.theta[-1]
    assert -0.40 < err_y < -0.25
    assert 1.25 < run.final.theta / planned < 1.45


def test_a_move_with_little_margin_at_break_away_sticks() -> None:
    """docs/design.md §5: x = 0.2, y = -0.1 in sticks after about a milliradian."""
    table = table_for("prototype", 0.2, -0.1)
    run = play(rig("prototype"), table)
    assert table.trajectory.theta[-1] > 0.05
    assert 0.0 < run.final.theta < 0.003


@pytest.mark.parametrize(("name", "x_in", "y_in"), [("prototype", 0.1378, 0.1378), ("model", 1, 1)])
def test_halving_the_step_changes_the_final_joints_by_less_than_1e_4_of_the_travel(
    name: str, x_in: float, y_in: float
) -> None:
    table = table_for(name, x_in, y_in)
    coarse = play(rig(name), table)
    fine = play(rig(name), table, step=0.0003)
    start = home_pose(rig(name))
    for axis, origin in (("theta", start.theta), ("xoa", start.xoa)):
        travel = abs(getattr(coarse, axis)[-1] - origin)
        assert travel > 0.0
        assert abs(getattr(fine, axis)[-1] - getattr(coarse, axis)[-1]) < 1e-4 * travel


def test_samples_are_taken_at_the_start_of_each_tick_and_at_the_end() -> None:
    table = table_for("prototype", 0.1378, 0.1378)
    ticks = len(table.theta.dac)
    run = play(rig("prototype"), table)
    assert len(run.t) == len(run.theta) == len(run.xoa) == ticks + SETTLE_TICKS + 1
    np.testing.assert_allclose(run.t, np.arange(ticks + SETTLE_TICKS + 1) * 0.01)
    start = home_pose(rig("prototype"))
    assert (run.theta[0], run.xoa[0]) == (start.theta, start.xoa)
    # the first D/A value (0 V at rest) is played during tick 0: nothing has moved at 1
    assert (run.theta[1], run.xoa[1]) == (start.theta, start.xoa)
    assert run.theta[2] != start.theta


def test_simulate_dac_refuses_tables_of_different_lengths() -> None:
    with pytest.raises(ValueError, match="dac_xoa"):
        simulate_dac(rig("prototype"), home_pose(rig("prototype")), [0.0, 1.0], [0.0])
