"""The output-error fit on the plant model: from an experiment on a motor whose R, Kt and
gearing all differ from the config's, it recovers the effective values that make the
config's model show what the motor shows, holds what it cannot see, states its
uncertainty, and the regression it starts from is near them."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from prctl.boards.registry import open_board
from prctl.clock import VirtualClock
from prctl.config import RigConfig, load_rig, with_plant
from prctl.identify.estimate import model_observed, motor_values, observe, starting_values
from prctl.identify.experiment import run_experiment
from prctl.identify.fit import (
    EXPERIMENT_KEYS,
    MOVE_KEYS,
    AxisFit,
    Window,
    fit_axis,
    residual_counts,
    with_motor,
)
from prctl.identify.windows import breakaway_dac, fit_plan, ramp_windows
from prctl.records.reader import RunRecord, load_run
from prctl.runner import MoveOptions

#: the rig's theta motor with twice its R, 0.6 times its gearing, Kt and Kb 10 % up
PLANT = """
[theta.motor]
R = "46.5 ohm"
gear_ratio = 252.18
Kt = "3.1157 ozf*in/A"
Kb = "0.022 V*s/rad"
"""


@pytest.fixture(scope="module")
def record(tmp_path_factory: pytest.TempPathFactory) -> RunRecord:
    tmp = tmp_path_factory.mktemp("fit")
    (tmp / "plant.toml").write_text(PLANT)
    rig = load_rig("prototype")
    clock = VirtualClock()
    with open_board(f"sim://?plant={tmp / 'plant.toml'}", rig, clock) as board:
        result = run_experiment(rig, board, clock, ("theta",), MoveOptions(runs_dir=tmp / "runs"))
    assert result.status == "completed", result.reason
    return load_run(result.run_dir)


@pytest.fixture(scope="module")
def truth(record: RunRecord) -> dict[str, float]:
    rig = load_rig("prototype")
    plant = with_plant(rig, str(Path(record.path).parent.parent / "plant.toml"))
    return motor_values(rig, "theta", model_observed(plant, "theta"))


@pytest.fixture(scope="module")
def windows(record: RunRecord) -> list[Window]:
    return fit_plan([record], ("theta",))["theta"]


@pytest.fixture(scope="module")
def fitted(record: RunRecord, windows: list[Window]) -> AxisFit:
    rig = load_rig("prototype")
    start = starting_values(rig, {"theta": windows}, {"theta": breakaway_dac([record], "theta")})
    return fit_axis(
        rig, "theta", windows, EXPERIMENT_KEYS, start["theta"], ramp_windows([record], "theta")
    )


def test_the_fit_recovers_the_effective_values(fitted: AxisFit, truth: dict[str, float]) -> None:
    for key, within in (("J", 0.05), ("Tc", 0.01), ("Ts", 0.01), ("gear_ratio", 0.01)):
        assert fitted.values[key] == pytest.approx(truth[key], rel=within), key
    # the plant's own gearing is not what the config's Kb makes of its damping
    assert fitted.values["gear_ratio"] > 252.18 * 1.05
    # about the quantisation is left (a uniform error of one count has an RMS of
    # 1/sqrt(12)), and the Stribeck velocity's few hundredths, which the pots barely show
    assert fitted.rms_counts < 0.6 and fitted.rms_counts_config > 5


def test_the_regression_starts_it_near(record: RunRecord, windows: list[Window]) -> None:
    rig = load_rig("prototype")
    plant = with_plant(rig, str(Path(record.path).parent.parent / "plant.toml"))
    seen = observe(rig, windows, breakaway_dac([record], "theta") or 0.0)
    true = model_observed(plant, "theta")
    # within a tenth: a start for the fit, which places them to a percent
    assert seen.k_v == pytest.approx(true.k_v, rel=0.1)
    assert seen.u_c == pytest.approx(true.u_c, rel=0.1)
    # the ramps stop just past break-away
    assert true.u_s <= seen.u_s < 1.1 * true.u_s


def test_errors_are_stated_and_the_unobservable_is_held(fitted: AxisFit) -> None:
    for key in EXPERIMENT_KEYS:
        assert 0 < fitted.errors[key] < 0.05 * fitted.values[key]
    assert set(fitted.held) == {"R, Kt, Kb, D, L"}
    assert "effective values" in fitted.held["R, Kt, Kb, D, L"]
    assert fitted.simulations > len(EXPERIMENT_KEYS)


def test_the_identified_model_explains_the_record(fitted: AxisFit, windows: list[Window]) -> None:
    rig: RigConfig = with_motor(load_rig("prototype"), "theta", fitted.values)
    assert np.sqrt(np.mean(residual_counts(rig, windows) ** 2)) == pytest.approx(
        fitted.rms_counts, rel=1e-6
    )


def test_a_move_fits_fewer_values_and_says_why(windows: list[Window]) -> None:
    fit = fit_axis(load_rig("prototype"), "theta", windows[:1], MOVE_KEYS)
    assert set(fit.values) == set(MOVE_KEYS)
    assert {"J", "Ts", "gear_ratio", "stribeck_velocity"} <= set(fit.held)
