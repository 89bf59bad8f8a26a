"""The identification experiment's excitation decides on the joint as it goes: on motors
whose break-away volts and speeds are a third or three times the config's, its ramps stop
where the joint moves, its holds stay inside their share of the travel as measured, each
stretch starts from where the joint rests, and a joint that never moves is reported."""

from __future__ import annotations

from dataclasses import dataclass
from itertools import pairwise

import numpy as np
import pytest

from prctl.config import RigConfig, load_rig
from prctl.errors import ConfigError, SafetyError
from prctl.identify.estimate import model_observed
from prctl.identify.excitation import (
    DIRECTIONS,
    FINE_RATE,
    TRAVEL_SHARE,
    check_room,
    count,
)
from prctl.identify.experiment import ExcitationLaw, frame_table
from prctl.identify.fit import with_motor
from prctl.plan.moveplan import home_pose
from prctl.plan.planner import Pose
from prctl.plant.coupled import Plant
from prctl.plant.electronics import Converter, motor_volts
from prctl.runner.control import Schedule
from prctl.runner.start import StartPose

#: the plants: the config's motor, one breaking away at a third of its volts and running
#: three times as fast (a third of the gearing), one at three times the volts and a third
#: of the speed (three times the gearing and R)
PLANTS = {
    "config": {},
    "fast": {"gear_ratio": 1 / 3, "Tc": 1 / 3, "Ts": 1 / 3, "J": 9.0},
    "slow": {"gear_ratio": 3.0, "R": 3.0},
}


@dataclass(frozen=True)
class Played:
    rig: RigConfig
    plant: RigConfig
    start: Pose
    law: ExcitationLaw
    theta: np.ndarray
    dac: np.ndarray


def plant_of(rig: RigConfig, name: str) -> RigConfig:
    motor = rig.theta.motor
    return with_motor(rig, "theta", {k: getattr(motor, k) * f for k, f in PLANTS[name].items()})


def play(rig: RigConfig, plant_rig: RigConfig, start: Pose, ticks: int = 20_000) -> Played:
    """The law on the plant model in closed loop, tick by tick, the pots quantised."""
    schedule = Schedule.from_table(frame_table(rig, StartPose(start, 0.0, 0.0, 1), ticks), 0)
    law = ExcitationLaw(rig, schedule, StartPose(start, 0.0, 0.0, 1), ("theta",))
    plant = Plant(plant_rig, start)
    adc = Converter(*rig.daq.ai_range, rig.daq.ai_bits)
    dac = Converter(*rig.daq.ao_range, rig.daq.ao_bits)
    gain = rig.theta.sensor_gain
    theta, out = [], []
    for k in range(ticks):
        measured = adc.convert(plant.theta / gain) * gain
        u_theta, u_xoa = law.command(k, measured, plant.xoa)
        theta.append(plant.theta)
        out.append(u_theta / rig.daq.amp_gain)
        if law.settled:
            break
        volts = (dac.convert(u_theta / rig.daq.amp_gain), dac.convert(u_xoa / rig.daq.amp_gain))
        plant.advance(*motor_volts(plant_rig, volts), rig.control.period)
    return Played(rig, plant_rig, start, law, np.array(theta), np.array(out))


@pytest.fixture(scope="module", params=list(PLANTS))
def played(request: pytest.FixtureRequest) -> Played:
    rig = load_rig("prototype")
    return play(rig, plant_of(rig, request.param), home_pose(rig))


def test_it_ends_with_four_stretches_one_after_the_other(played: Played) -> None:
    law = played.law
    assert law.settled
    (segment,) = law.identify["segments"]
    stretches = law.identify["stretches"]
    assert [s["direction"] for s in stretches] == list(DIRECTIONS)
    assert stretches[0]["start"] == 0 and segment["stop"] == stretches[-1]["stop"]
    for before, after in pairwise(stretches):
        assert before["stop"] == after["start"]
    assert played.dac[-1] == 0.0


def test_the_ramps_stop_where_the_joint_lets_go(played: Played) -> None:
    seen = model_observed(played.plant, "theta")
    true_dac = seen.u_s / played.rig.daq.amp_gain
    stretches = played.law.identify["stretches"]
    # the first ramp searches fast from a few D/A steps; the later ones climb slowly from
    # below what the first saw, and stop a few ticks past the true break-away
    for stretch in stretches:
        assert stretch["breakaway_dac_v"] >= true_dac
    for stretch in stretches[1:]:
        assert stretch["breakaway_dac_v"] <= 1.15 * true_dac
        ramp = np.abs(played.dac[stretch["start"] : stretch["ramp_stop"]])
        steps = np.diff(ramp)
        assert ramp[0] < 0.9 * true_dac and np.all(steps <= FINE_RATE * ramp[1:] + 1e-12)


def test_the_joint_stays_within_its_share_of_the_room_it_moves_into(played: Played) -> None:
    low, high = played.rig.theta.travel
    margin = 10 * count(played.rig, "theta")
    for stretch in played.law.identify["stretches"]:
        part = played.theta[stretch["start"] : stretch["stop"]]
        origin = part[0]
        room = high - origin if stretch["direction"] > 0 else origin - low
        used = stretch["direction"] * (part - origin)
        # the holds end on their share; the ramp down and the stop add a little
        assert used.max() <= 1.25 * TRAVEL_SHARE * room + margin
        assert used.max() > 0.05 * TRAVEL_SHARE * room


def test_each_stretch_starts_from_where_the_joint_rests(played: Played) -> None:
    stretches = played.law.identify["stretches"]
    one = count(played.rig, "theta")
    for after in stretches[1:]:
        rest = played.theta[after["start"] - 20 : after["start"]]
        assert np.ptp(rest) < 2 * one  # at rest
        # its ramp stopped once the joint had moved a few counts from there
        moved = after["direction"] * (played.theta[after["ramp_stop"]] - rest.mean())
        assert 2 * one < moved < 20 * one
    # and not back at the experiment's start pose
    ends = [played.theta[s["stop"] - 1] for s in stretches]
    assert max(abs(e - played.start.theta) for e in ends) > 50 * count(played.rig, "theta")


def test_the_levels_adapt_to_a_fast_joint() -> None:
    rig = load_rig("prototype")
    fast = play(rig, plant_of(rig, "fast"), home_pose(rig)).law.identify["stretches"]
    first, later = fast[0], fast[-1]
    ratio = [h / s["breakaway_dac_v"] for s in (first, later) for h in s["holds_dac_v"][:2]]
    assert ratio[2] < ratio[0] and ratio[3] < ratio[1]
    assert "travel" in first["holds_ended"]


def test_a_joint_that_never_moves_is_reported_at_the_da_limit() -> None:
    rig = load_rig("prototype")
    motor = rig.theta.motor
    stuck = with_motor(rig, "theta", {"Ts": motor.Ts * 100, "Tc": motor.Tc * 100})
    with pytest.raises(SafetyError) as raised:
        play(rig, stuck, home_pose(rig))
    assert str(raised.value) == (
        "theta did not move with its D/A at +5.00 V (the D/A's limit): its motor is "
        "stuck, unpowered or disconnected"
    )


def test_a_start_without_room_is_refused_before_anything_moves() -> None:
    rig = load_rig("prototype")
    home = home_pose(rig)
    check_room(rig, Pose(0.9, home.xoa), ("theta",))
    with pytest.raises(ConfigError, match=r"theta = 0\.99 rad is too near its travel"):
        check_room(rig, Pose(0.99, home.xoa), ("theta",))
