"""Measured-vs-simulated metrics on paths whose differences are known by construction."""

from __future__ import annotations

import numpy as np
import pytest

from prctl.comparison import compare_joint, overshoot_pu

T = np.arange(101, dtype=np.float64) * 0.01
PLANNED = np.linspace(0.0, 0.5, T.size)


def test_a_constant_offset_is_its_own_rms_and_max() -> None:
    result = compare_joint(T, PLANNED + 0.02, T, PLANNED, planned=PLANNED, measured_final=0.52)
    assert result.rms_difference == pytest.approx(0.02)
    assert result.max_abs_difference == pytest.approx(0.02)
    assert result.measured_overshoot_pu == pytest.approx(0.02 / 0.5)
    assert result.simulated_overshoot_pu == pytest.approx(0.0, abs=1e-12)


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


def test_overshoot_is_signed_per_unit_of_stroke() -> None:
    assert overshoot_pu(-0.4, 0.0, -0.3) == pytest.approx(1 / 3)
    assert overshoot_pu(-0.2, 0.0, -0.3) == pytest.approx(-1 / 3)
    assert overshoot_pu(0.1, 0.2, 0.2) is None
