"""The output-error fit on the plant model: recovers what the excitation shows, holds
what it cannot, and states its uncertainty."""

from __future__ import annotations

import numpy as np
import pytest

from prctl.config import load_rig
from prctl.identify.excitation import design
from prctl.identify.fit import (
    EXPERIMENT_KEYS,
    MOVE_KEYS,
    AxisFit,
    Window,
    fit_axis,
    residual_counts,
    with_motor,
)
from prctl.plan.moveplan import home_pose
from prctl.plant.electronics import Converter
from prctl.plant.playback import simulate_dac

TRUE = {"J": 0.95, "Tc": 1.05, "Ts": 0.9, "D": 1.0}


@pytest.fixture(scope="module")
def window() -> Window:
    """The theta experiment played on a rig whose motor differs from the config's."""
    rig = load_rig("prototype")
    start = home_pose(rig)
    excitation = design(rig, start, ("theta",))
    motor = rig.theta.motor
    truth = with_motor(rig, "theta", {k: getattr(motor, k) * f for k, f in TRUE.items()})
    run = simulate_dac(truth, start, excitation.dac_theta, excitation.dac_xoa)
    adc = Converter(*rig.daq.ai_range, rig.daq.ai_bits)
    pot = np.array([adc.convert(v) for v in run.theta[:-1] / rig.theta.sensor_gain])
    return Window("theta", start, excitation.dac_theta, excitation.dac_xoa, pot, "synthetic")


@pytest.fixture(scope="module")
def fitted(window: Window) -> AxisFit:
    return fit_axis(load_rig("prototype"), "theta", [window], EXPERIMENT_KEYS)


def test_the_fit_recovers_the_rigs_motor(fitted: AxisFit) -> None:
    for key, within in (("J", 0.03), ("Tc", 0.01), ("Ts", 0.01)):
        assert fitted.values[key] == pytest.approx(fitted.config[key] * TRUE[key], rel=within)
    # quantisation alone is left: a uniform error of one count has an RMS of 1/sqrt(12)
    assert fitted.rms_counts < 0.4 and fitted.rms_counts_config > 5


def test_errors_are_stated_and_the_unobservable_is_held(fitted: AxisFit) -> None:
    for key in EXPERIMENT_KEYS:
        assert 0 < fitted.errors[key] < 0.05 * fitted.values[key] + 1e-7
    assert set(fitted.held) == {"R, Kt, L, gear_ratio", "Kb", "stribeck_velocity"}
    assert "one damping" in fitted.held["Kb"]
    assert fitted.simulations > len(EXPERIMENT_KEYS)


def test_the_identified_model_explains_the_record(fitted: AxisFit, window: Window) -> None:
    rig = with_motor(load_rig("prototype"), "theta", fitted.values)
    assert np.sqrt(np.mean(residual_counts(rig, [window]) ** 2)) == pytest.approx(
        fitted.rms_counts, rel=1e-6
    )


def test_a_move_fits_fewer_values_and_says_why(window: Window) -> None:
    short = Window(
        "theta",
        window.start,
        window.dac_theta[:600],
        window.dac_xoa[:600],
        window.pot[:600],
        "synthetic",
    )
    fit = fit_axis(load_rig("prototype"), "theta", [short], MOVE_KEYS)
    assert set(fit.values) == set(MOVE_KEYS)
    assert {"J", "Ts", "D", "Kb"} <= set(fit.held)
