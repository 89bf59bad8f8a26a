"""The identification experiment's table: one axis at a time, slow through break-away in
both directions, inside its share of the travel by the config's own model."""

from __future__ import annotations

import numpy as np
import pytest

from prctl.config import RigConfig, load_rig
from prctl.errors import ConfigError
from prctl.identify.excitation import (
    SLOW,
    TRAVEL_SHARE,
    Excitation,
    breakaway_dac,
    design,
)
from prctl.plan.moveplan import home_pose
from prctl.plan.planner import Pose
from prctl.plant.playback import simulate_dac


@pytest.fixture(scope="module", params=["prototype", "model"])
def rig(request: pytest.FixtureRequest) -> RigConfig:
    return load_rig(request.param)


@pytest.fixture(scope="module")
def excitation(rig: RigConfig) -> Excitation:
    return design(rig, home_pose(rig))


def test_each_axis_is_driven_alone_in_turn(excitation: Excitation) -> None:
    theta, xoa = excitation.segments
    assert (theta.axis, xoa.axis) == ("theta", "xoa")
    assert theta.start == 0 and theta.stop == xoa.start and xoa.stop == excitation.ticks
    assert np.all(excitation.dac_xoa[: theta.stop] == 0.0)
    assert np.all(excitation.dac_theta[xoa.start :] == 0.0)
    assert np.abs(excitation.dac_theta).max() > 0 and np.abs(excitation.dac_xoa).max() > 0


def test_the_ramp_is_slow_through_break_away_in_both_directions(
    rig: RigConfig, excitation: Excitation
) -> None:
    for segment, dac in zip(
        excitation.segments, (excitation.dac_theta, excitation.dac_xoa), strict=True
    ):
        volts = dac[segment.start : segment.stop]
        v_b = breakaway_dac(rig, segment.axis)
        steps = np.diff(volts)
        # wherever the command is between 0.5 and the slow ramp's top, times Ts's volts,
        # and still rising in magnitude, it rises by at most 0.5 % of them a tick
        for sign in (1.0, -1.0):
            rising = (sign * steps > 0) & (0.5 * v_b < sign * volts[:-1])
            rising &= sign * volts[:-1] < SLOW[0] * v_b
            assert rising.sum() > 400  # four slow ramps' worth over both directions
            assert np.all(sign * steps[rising] <= 0.0051 * v_b + 1e-12)
        # as much driven one way as the other: the joint comes back
        assert volts.sum() == pytest.approx(0.0, abs=1e-9)
        assert volts[-1] == 0.0


def test_the_config_model_stays_in_its_share_of_the_travel(
    rig: RigConfig, excitation: Excitation
) -> None:
    start = home_pose(rig)
    run = simulate_dac(rig, start, excitation.dac_theta, excitation.dac_xoa)
    for axis, joint in (("theta", run.theta), ("xoa", run.xoa)):
        low, high = getattr(rig, axis).travel
        here = getattr(start, axis)
        room = TRAVEL_SHARE * min(here - low, high - here)
        assert np.abs(joint - here).max() <= room
        # and it uses a good part of it: the holds are not cut for nothing
        assert np.abs(joint - here).max() > 0.2 * room


def test_less_room_shortens_the_holds_then_refuses() -> None:
    rig = load_rig("prototype")
    home = home_pose(rig)
    full = design(rig, home, ("theta",))
    nearer = design(rig, Pose(0.2, home.xoa), ("theta",))
    assert nearer.hold_scale["theta"] < full.hold_scale["theta"]
    assert nearer.ticks < full.ticks
    with pytest.raises(ConfigError, match=r"theta = 0\.9 rad is too near its travel"):
        design(rig, Pose(0.9, home.xoa), ("theta",))
