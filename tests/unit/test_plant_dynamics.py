"""The plant's right-hand side against the numpy link loads and the motor equations."""

from __future__ import annotations

import math

import numpy as np
import pytest

from prctl.config import Motor, load_rig
from prctl.plan.links import link_loads
from prctl.plant.dynamics import Drives, make_rates
from prctl.plant.electronics import Converter, amplifier


def sliding_friction(m: Motor, w: float) -> float:
    return math.copysign(m.Tc + (m.Ts - m.Tc) * math.exp(-((w / m.stribeck_velocity) ** 2)), w) + (
        m.D * w
    )


@pytest.mark.parametrize("theta", [0.0, 0.6, -0.9])
@pytest.mark.parametrize(("w_theta", "w_xoa"), [(3.0, -40.0), (-0.5, 0.8), (200.0, 150.0)])
def test_both_axes_sliding_satisfy_each_motors_equation_with_the_link_loads(
    theta: float, w_theta: float, w_xoa: float
) -> None:
    rig = load_rig("prototype")
    volts = (3.0, -2.5)
    rates = make_rates(Drives.of(rig), volts, (0.0, 0.0))
    dw_theta, dw_xoa, _, _ = rates(
        theta, w_theta, w_xoa, 0.0, 0.0, math.copysign(1, w_theta), math.copysign(1, w_xoa)
    )
    n_theta = rig.theta.motor.gear_ratio
    assert rig.xoa.motor.radius is not None
    n_xoa = rig.xoa.motor.gear_ratio / rig.xoa.motor.radius
    tau, force = link_loads(
        rig.geometry,
        np.array([theta]),
        np.array([w_theta / n_theta]),
        np.array([dw_theta / n_theta]),
        np.array([dw_xoa / n_xoa]),
    )
    for motor, w, dw, volt, load in (
        (rig.theta.motor, w_theta, dw_theta, volts[0], float(tau[0]) / n_theta),
        (rig.xoa.motor, w_xoa, dw_xoa, volts[1], float(force[0]) / n_xoa),
    ):
        current = (volt - motor.Kb * w) / motor.R
        applied = motor.Kt * current - sliding_friction(motor, w) - load
        assert motor.J * dw == pytest.approx(applied, rel=1e-9, abs=1e-15)


def test_the_inductive_current_follows_its_electrical_equation() -> None:
    rig = load_rig("model")
    m = rig.theta.motor
    assert m.L is not None
    rates = make_rates(Drives.of(rig), (6.0, 0.0), (0.0, 0.0))
    _, _, di_theta, di_xoa = rates(0.2, 10.0, 0.0, 0.3, 0.0, 1.0, 0.0)
    assert di_theta == pytest.approx((6.0 - m.R * 0.3 - m.Kb * 10.0) / m.L)
    assert di_xoa == 0.0


def test_a_converter_rounds_to_its_codes_and_clamps_to_its_range() -> None:
    dac = Converter(-5.0, 5.0, 12)
    lsb = 10.0 / 4096
    assert dac.lsb == lsb
    assert dac.convert(0.0) == 0.0
    assert dac.convert(0.6 * lsb) == lsb
    assert dac.convert(-0.4 * lsb) == 0.0
    assert dac.convert(1.2345) == pytest.approx(1.2345, abs=lsb / 2)
    assert (dac.convert(1.2345) + 5.0) / lsb == pytest.approx(round((1.2345 + 5.0) / lsb))
    assert dac.convert(5.0) == 5.0 - lsb  # the top code is one LSB short of the range
    assert dac.convert(7.0) == 5.0 - lsb
    assert dac.convert(-9.0) == -5.0


def test_the_amplifier_multiplies_and_clips_at_the_supply() -> None:
    assert amplifier(1.5, 2.0, 24.0) == 3.0
    assert amplifier(-20.0, 2.0, 24.0) == -24.0
    assert amplifier(13.0, 2.0, 24.0) == 24.0
