"""Measured-vs-simulated metrics on paths whose differences are known by construction."""

from __future__ import annotations

import numpy as np
import pytest

from prctl.comparison import compare_joint, final_error_pu, overshoot_pu

T = np.arange(101, dtype=np.float64) * 0.01
PLANNED = np.linspace(0.0, 0.5, T.size)


def test_a_constant_offset_is_its_own_rms_and_max() -> None:
    result = compare_joint(T, PLANNED + 0.02, T, PLANNED, planned=PLANNED, measured_final=0.52)
    assert result.rms_difference == pytest.approx(0.02)
    assert result.max_abs_difference == pytest.approx(0.02)
    assert result.measured_final_error_pu == pytest.approx(0.02 / 0.5)
    assert result.simulated_final_error_pu == pytest.approx(0.0, abs=1e-12)
    # the offset path ran past the goal and stayed there: a final error, no overshoot
    assert result.measured_overshoot_pu == 0.0


def test_the_simulation_is_resampled_onto_the_measured_ticks() -> None:
    fine_t = np.arange(1001, dtype=np.float64) * 0.001
    fine = np.linspace(0.0, 0.5, fine_t.size)  # the same straight line, ten times denser
    result = compare_joint(T, PLANNED, fine_t, fine, planned=PLANNED, measured_final=0.5)
    assert result.rms_difference == pytest.approx(0.0, abs=1e-12)
    assert result.simulated_final == pytest.approx(0.5)


def test_a_single_spike_shows_in_max_not_much_in_rms() -> None:
    measured = PLANNED.copy()
    measured[40] += 0.1
    result = compare_joint(T, measured, T, PLANNED, planned=PLANNED, measured_final=0.5)
    assert result.max_abs_difference == pytest.approx(0.1)
    assert result.rms_difference == pytest.approx(0.1 / np.sqrt(T.size))


def test_final_error_is_signed_per_unit_of_stroke() -> None:
    assert final_error_pu(-0.4, 0.0, -0.3) == pytest.approx(1 / 3)
    assert final_error_pu(-0.2, 0.0, -0.3) == pytest.approx(-1 / 3)
    assert final_error_pu(0.1, 0.2, 0.2) is None


def test_a_monotonic_over_travel_is_no_overshoot() -> None:
    # the printed prototype motors' rotation: a third past the goal, never coming back
    path = np.linspace(0.0, -0.4, 50)
    assert overshoot_pu(path, -0.4, 0.0, -0.3) == 0.0
    assert final_error_pu(-0.4, 0.0, -0.3) == pytest.approx(1 / 3)


def test_an_overshoot_goes_past_the_goal_and_comes_back() -> None:
    swing = np.concatenate([np.linspace(0.0, -0.36, 30), np.linspace(-0.36, -0.3, 20)])
    assert overshoot_pu(swing, -0.3, 0.0, -0.3) == pytest.approx(0.2)
    # back only part of the way: the part it came back is the overshoot beyond its end
    assert overshoot_pu(swing, -0.33, 0.0, -0.3) == pytest.approx(0.1)
    # short of the goal after the swing: the whole swing past the goal counts
    assert overshoot_pu(swing, -0.27, 0.0, -0.3) == pytest.approx(0.2)


def test_overshoot_below_rounding_is_none_and_without_a_stroke_undefined() -> None:
    path = np.array([0.0, 0.5 + 1e-9, 0.5])
    assert overshoot_pu(path, 0.5, 0.0, 0.5) == 0.0
    assert overshoot_pu(path, 0.5, 0.2, 0.2) is None
    assert overshoot_pu(np.array([]), 0.5, 0.0, 0.5) is None
