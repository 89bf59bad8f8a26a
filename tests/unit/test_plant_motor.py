"""One axis of the plant against closed forms: constant voltage, friction, break-away."""

from __future__ import annotations

import cmath
import math

import pytest

from prctl.config import Motor, RigConfig, load_rig
from prctl.errors import ConfigError
from prctl.plan.moveplan import home_pose
from prctl.plant import Plant

PERIOD = 0.01


def with_motor(rig: RigConfig, axis: str, **changes: float | None) -> RigConfig:
    """The rig with some of one axis's motor values replaced (SI)."""
    ax = getattr(rig, axis)
    motor: Motor = ax.motor.model_copy(update=changes)
    return rig.model_copy(update={axis: ax.model_copy(update={"motor": motor})})


def theta_inertia_at_motor(rig: RigConfig) -> float:
    """J plus the link's own inertia about theta (xoa held), reflected to the shaft."""
    g = rig.geometry
    link = g.m2 * g.l2**2 + g.m3 * g.l1**2 + g.izz2
    return rig.theta.motor.J + link / rig.theta.motor.gear_ratio**2


def run(plant: Plant, volts: float, seconds: float, axis: str = "theta") -> list[float]:
    """Motor speeds at the end of each control period with `volts` on one axis."""
    speeds = []
    for _ in range(round(seconds / PERIOD)):
        if axis == "theta":
            plant.advance(volts, 0.0, PERIOD)
            speeds.append(plant.w_theta)
        else:
            plant.advance(0.0, volts, PERIOD)
            speeds.append(plant.w_xoa)
    return speeds


def test_frictionless_motor_without_inductance_is_first_order() -> None:
    rig = with_motor(load_rig("prototype"), "theta", D=0.0, Tc=0.0, Ts=0.0)
    m = rig.theta.motor
    volts = 6.0
    tau = theta_inertia_at_motor(rig) * m.R / (m.Kt * m.Kb)
    w_final = volts / m.Kb
    speeds = run(Plant(rig, home_pose(rig)), volts, 5 * tau)
    for k, w in enumerate(speeds, start=1):
        expected = w_final * (1.0 - math.exp(-k * PERIOD / tau))
        assert w == pytest.approx(expected, abs=0.005 * w_final)


def test_frictionless_motor_with_inductance_is_second_order() -> None:
    rig = with_motor(load_rig("model"), "theta", D=0.0, Tc=0.0, Ts=0.0)
    m = rig.theta.motor
    assert m.L is not None
    volts = 8.0
    j = theta_inertia_at_motor(rig)
    # J w' = Kt i, L i' = V - R i - Kb w: lambda² + (R/L) lambda + Kt Kb/(J L) = 0
    b, c = m.R / m.L, m.Kt * m.Kb / (j * m.L)
    root = cmath.sqrt(b * b - 4 * c)
    l1, l2 = (-b + root) / 2, (-b - root) / 2
    w_final = volts / m.Kb
    plant = Plant(rig, home_pose(rig))
    # resolve the electrical transient: sample every step for the first period
    for n in range(1, plant.steps_per_period + 1):
        plant.advance(volts, 0.0, plant.step)
        t = n * plant.step
        expected = w_final * (1 + (l2 * cmath.exp(l1 * t) - l1 * cmath.exp(l2 * t)) / (l1 - l2))
        assert plant.w_theta == pytest.approx(expected.real, abs=0.005 * w_final)
    for k, w in enumerate(run(plant, volts, 0.1), start=2):
        t = k * PERIOD
        expected = w_final * (1 + (l2 * cmath.exp(l1 * t) - l1 * cmath.exp(l2 * t)) / (l1 - l2))
        assert w == pytest.approx(expected.real, abs=0.005 * w_final)


@pytest.mark.parametrize("rig_name", ["prototype", "model"])
@pytest.mark.parametrize("axis", ["theta", "xoa"])
def test_steady_speed_with_coulomb_friction(rig_name: str, axis: str) -> None:
    rig = load_rig(rig_name)
    m: Motor = getattr(rig, axis).motor
    volts = 7.0
    expected = (m.Kt * volts / m.R - m.Tc) / (m.D + m.Kt * m.Kb / m.R)
    speeds = run(Plant(rig, home_pose(rig)), volts, 1.0, axis)
    assert speeds[-1] == pytest.approx(expected, rel=1e-4)


@pytest.mark.parametrize("rig_name", ["prototype", "model"])
@pytest.mark.parametrize("axis", ["theta", "xoa"])
@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_below_break_away_the_shaft_stays_exactly_still(
    rig_name: str, axis: str, sign: float
) -> None:
    rig = load_rig(rig_name)
    m: Motor = getattr(rig, axis).motor
    start = home_pose(rig)
    plant = Plant(rig, start)
    run(plant, sign * 0.99 * m.Ts * m.R / m.Kt, 3.0, axis)
    assert (plant.theta, plant.xoa) == (start.theta, start.xoa)
    assert (plant.w_theta, plant.w_xoa) == (0.0, 0.0)
    assert plant.stuck_theta and plant.stuck_xoa


@pytest.mark.parametrize("rig_name", ["prototype", "model"])
@pytest.mark.parametrize("axis", ["theta", "xoa"])
@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_just_above_break_away_the_shaft_moves(rig_name: str, axis: str, sign: float) -> None:
    rig = load_rig(rig_name)
    m: Motor = getattr(rig, axis).motor
    start = home_pose(rig)
    plant = Plant(rig, start)
    speeds = run(plant, sign * 1.01 * m.Ts * m.R / m.Kt, 1.0, axis)
    assert sign * speeds[-1] > 1.0
    moved = plant.theta - start.theta if axis == "theta" else plant.xoa - start.xoa
    assert sign * moved > 0.0
    assert getattr(plant, f"stuck_{axis}") is False


def test_a_coasting_shaft_stops_and_stays_still() -> None:
    rig = load_rig("prototype")
    plant = Plant(rig, home_pose(rig))
    run(plant, 5.0, 0.5)
    assert plant.w_theta > 100.0
    run(plant, 0.0, 0.5)
    assert plant.stuck_theta and plant.w_theta == 0.0
    resting = plant.theta
    run(plant, 0.0, 2.0)
    assert plant.theta == resting and plant.w_theta == 0.0


def test_a_reversed_voltage_stops_the_shaft_then_drives_it_back() -> None:
    rig = load_rig("prototype")
    m = rig.theta.motor
    plant = Plant(rig, home_pose(rig))
    run(plant, 5.0, 0.3)
    speeds = run(plant, -5.0, 0.5)
    assert min(speeds) < 0.0 < speeds[0]
    expected = -(m.Kt * 5.0 / m.R - m.Tc) / (m.D + m.Kt * m.Kb / m.R)
    assert speeds[-1] == pytest.approx(expected, rel=1e-3)


@pytest.mark.parametrize(("share_of_stiction", "moves"), [(2.0, True), (0.99, False)])
def test_an_external_load_beyond_the_stiction_drives_the_joint_backwards(
    share_of_stiction: float, moves: bool
) -> None:
    rig = load_rig("prototype")
    m = rig.theta.motor
    plant = Plant(rig, home_pose(rig))
    plant.load_theta = share_of_stiction * m.Ts * m.gear_ratio  # N m at the joint
    run(plant, 0.0, 0.5)
    assert (plant.theta < 0.0 and plant.w_theta < 0.0) is moves
    assert (plant.theta == 0.0 and plant.stuck_theta) is not moves


def test_steps_fit_the_control_period_exactly() -> None:
    rig = load_rig("prototype")
    plant = Plant(rig, home_pose(rig))
    assert plant.steps_per_period == 17
    assert plant.step == pytest.approx(0.01 / 17)
    assert Plant(rig, home_pose(rig), step=0.0003).steps_per_period == 34
    with pytest.raises(ValueError, match="whole number"):
        plant.advance(1.0, 1.0, 0.0015)


def test_an_electrical_time_constant_too_short_for_the_step_is_refused() -> None:
    rig = with_motor(load_rig("model"), "xoa", L=1e-5)
    with pytest.raises(ConfigError, match=r"xoa\.motor\.L.*too short"):
        Plant(rig, home_pose(rig))


@pytest.mark.parametrize("rig_name", ["prototype", "model"])
def test_a_stopped_motor_comes_to_rest(rig_name: str) -> None:
    rig = load_rig(rig_name)
    plant = Plant(rig, home_pose(rig))
    assert plant.at_rest
    run(plant, 5.0, 0.2)
    assert not plant.at_rest
    run(plant, 0.0, 1.0)
    assert plant.at_rest and plant.i_theta == pytest.approx(0.0, abs=1e-12)
    plant.load_theta = 1e-9
    assert not plant.at_rest
