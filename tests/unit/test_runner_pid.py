"""The PID: its terms, and no wind-up while the output is beyond the D/A's range."""

from __future__ import annotations

import pytest

from prctl.runner.pid import Pid

DT = 0.01


def make(kp: float = 0.0, ki: float = 0.0, kd: float = 0.0) -> Pid:
    return Pid(kp=kp, ki=ki, kd=kd, dt=DT, u_low=-10.0, u_high=10.0)


def test_proportional_adds_to_the_feedforward() -> None:
    pid = make(kp=100.0)
    assert pid.step(0.02, 1.5) == pytest.approx(3.5)
    assert pid.step(-0.01, 0.0) == pytest.approx(-1.0)


def test_integral_accumulates_error_times_dt() -> None:
    pid = make(ki=50.0)
    outputs = [pid.step(0.1, 0.0) for _ in range(4)]
    assert outputs == pytest.approx([0.05, 0.10, 0.15, 0.20])


def test_derivative_is_the_backward_difference_of_the_error() -> None:
    pid = make(kd=2.0)
    assert pid.step(0.1, 0.0) == 0.0  # no previous error: no kick on the first tick
    assert pid.step(0.13, 0.0) == pytest.approx(2.0 * 0.03 / DT)


def test_no_wind_up_while_saturated_and_unwinds_at_once() -> None:
    pid = make(kp=1.0, ki=100.0)
    for _ in range(50):
        pid.step(1.0, 9.5)  # feedforward + correction far beyond +10 V
    assert pid.integral < 0.01 + 1e-12  # only steps inside the range were integrated
    stored = pid.integral
    # the error reverses: the output leaves saturation on the very next tick
    u = pid.step(-0.5, 9.5)
    assert u < 10.0
    assert pid.integral == pytest.approx(stored - 0.5 * DT)


def test_saturated_low_keeps_integrating_toward_the_range() -> None:
    pid = make(ki=100.0)
    pid.integral = -0.2  # output at -20 V, below the range
    u = pid.step(0.5, 0.0)  # positive error pulls it back: integrate
    assert pid.integral == pytest.approx(-0.2 + 0.5 * DT)
    assert u == pytest.approx(100.0 * pid.integral)
    pid.step(-0.5, 0.0)  # pushes further below: frozen
    assert pid.integral == pytest.approx(-0.2 + 0.5 * DT)
