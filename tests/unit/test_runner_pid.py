"""The PID: its terms, the filtered derivative on the measurement, no wind-up while the
output is beyond the D/A's range, and the friction compensation while holding."""

from __future__ import annotations

import math

import pytest

from prctl.config import load_rig
from prctl.plan.moveplan import plan_table
from prctl.plan.planner import Pose
from prctl.runner.control import Landing, control_law
from prctl.runner.outcome import FINAL_SAMPLES
from prctl.runner.pid import Pid, friction_volts

DT = 0.01


def make(kp: float = 0.0, ki: float = 0.0, kd: float = 0.0, **extra: float) -> Pid:
    return Pid(kp=kp, ki=ki, kd=kd, dt=DT, u_low=-10.0, u_high=10.0, **extra)


def test_proportional_adds_to_the_feedforward() -> None:
    pid = make(kp=100.0)
    assert pid.step(0.02, 0.0, 0.0, 1.5, False) == pytest.approx(3.5)
    assert pid.step(0.0, 0.0, 0.01, 0.0, False) == pytest.approx(-1.0)


def test_integral_accumulates_error_times_dt() -> None:
    pid = make(ki=50.0)
    outputs = [pid.step(0.1, 0.0, 0.0, 0.0, False) for _ in range(4)]
    assert outputs == pytest.approx([0.05, 0.10, 0.15, 0.20])


def test_derivative_acts_on_the_measurement_not_the_set_point() -> None:
    pid = make(kd=2.0)
    assert pid.step(0.0, 0.0, 0.1, 0.0, False) == 0.0  # no previous sample: no kick
    assert pid.step(0.0, 0.0, 0.13, 0.0, False) == pytest.approx(-2.0 * 0.03 / DT)
    # a jump of the set point alone moves nothing through the derivative
    assert pid.step(5.0, 0.0, 0.13, 0.0, False) == 0.0


def test_the_derivative_reference_is_the_plans_velocity() -> None:
    pid = make(kd=2.0)
    pid.step(0.0, 3.0, 0.0, 0.0, False)
    # moving as planned: no derivative correction
    assert pid.step(0.03, 3.0, 0.03, 0.0, False) == pytest.approx(0.0)
    # lagging the plan's velocity: pushed along
    assert pid.step(0.06, 3.0, 0.04, 0.0, False) == pytest.approx(2.0 * (3.0 - 1.0))


def test_the_derivative_filter_smooths_a_step_of_the_measurement() -> None:
    a = math.exp(-2.0 * math.pi * 10.0 * DT)
    pid = make(kd=1.0, smoothing=a)
    pid.step(0.0, 0.0, 0.0, 0.0, False)
    first = pid.step(0.0, 0.0, 0.01, 0.0, False)
    second = pid.step(0.0, 0.0, 0.01, 0.0, False)
    assert first == pytest.approx(-(1.0 - a) * 0.01 / DT)
    assert second == pytest.approx(a * first)  # decays with the filter's pole


def test_no_wind_up_while_saturated_and_unwinds_at_once() -> None:
    pid = make(kp=1.0, ki=100.0)
    for _ in range(50):
        pid.step(1.0, 0.0, 0.0, 9.5, False)  # feedforward + correction far beyond +10 V
    assert pid.integral < 0.01 + 1e-12  # only steps inside the range were integrated
    stored = pid.integral
    # the error reverses: the output leaves saturation on the very next tick
    u = pid.step(0.0, 0.0, 0.5, 9.5, False)
    assert u < 10.0
    assert pid.integral == pytest.approx(stored - 0.5 * DT)


def test_saturated_low_keeps_integrating_toward_the_range() -> None:
    pid = make(ki=100.0)
    pid.integral = -0.2  # output at -20 V, below the range
    u = pid.step(0.5, 0.0, 0.0, 0.0, False)  # positive error pulls it back: integrate
    assert pid.integral == pytest.approx(-0.2 + 0.5 * DT)
    assert u == pytest.approx(100.0 * pid.integral)
    pid.step(0.0, 0.0, 0.5, 0.0, False)  # pushes further below: frozen
    assert pid.integral == pytest.approx(-0.2 + 0.5 * DT)


def test_friction_is_compensated_in_the_direction_of_the_push_only_while_holding() -> None:
    pid = make(kp=10.0, friction=0.7, tolerance=0.01)
    assert pid.step(0.0, 0.0, 0.0, 0.0, False) == 0.0
    assert pid.step(0.05, 0.0, 0.0, 0.0, False) == pytest.approx(0.5)  # moving: the table's
    assert pid.step(0.05, 0.0, 0.0, 0.0, True) == pytest.approx(0.5 + 0.7)
    assert pid.step(-0.05, 0.0, 0.0, 0.0, True) == pytest.approx(-0.5 - 0.7)
    # inside the tolerance noise must not flip +-Tc: no compensation
    assert pid.step(0.005, 0.0, 0.0, 0.0, True) == pytest.approx(0.05)


def test_friction_volts_balance_the_coulomb_torque_at_stall() -> None:
    motor = load_rig("prototype").theta.motor
    assert friction_volts(motor) * motor.Kt / motor.R == pytest.approx(motor.Tc)


def test_landing_needs_the_window_within_tolerance_and_still() -> None:
    landing = Landing(1.0)
    assert not any(landing.add(0.5) for _ in range(FINAL_SAMPLES - 1))
    assert landing.add(0.5)
    drifting = Landing(1.0)
    # mean within tolerance but moving across it: not landed
    assert not any(drifting.add(-0.9 + 0.2 * i) for i in range(FINAL_SAMPLES))


def test_pid_mode_uses_the_configs_cutoff_and_one_count_tolerance() -> None:
    rig = load_rig("prototype")
    table = plan_table(rig, Pose(0.0, rig.geometry.xoa_home), 0.003, 0.003)
    law = control_law(rig, table, 100, "pid")
    assert law.pids is not None
    pid_theta, _ = law.pids
    assert pid_theta.smoothing == pytest.approx(math.exp(-2 * math.pi * 20.0 * DT))
    assert pid_theta.tolerance == pytest.approx(0.2301 * 10.0 / 4096)
    assert pid_theta.friction == pytest.approx(friction_volts(rig.theta.motor))
    assert control_law(rig, table, 100, "feedforward").pids is None
