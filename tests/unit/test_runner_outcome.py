"""Final pose, error per unit (docs/design.md §7.6) and the per-axis progress of a move."""

from __future__ import annotations

import math

import numpy as np
import pytest

from prctl.config import RigConfig, load_rig
from prctl.plan.planner import Pose
from prctl.records.schema import COLUMNS, Column
from prctl.runner.outcome import final_pose, picture_error, reached


@pytest.fixture(scope="module")
def rig() -> RigConfig:
    return load_rig("prototype")


def pose_reaching(rig: RigConfig, x: float, y: float) -> Pose:
    """The pose that puts picture point (x, y) under the camera."""
    l1 = rig.geometry.l1
    theta = math.asin(-y / l1)
    return Pose(theta, rig.geometry.x_camera - x - l1 * math.cos(theta))


def test_on_target_is_zero_error(rig: RigConfig) -> None:
    error = picture_error(rig, 0.0035, -0.002, pose_reaching(rig, 0.0035, -0.002))
    assert error.x == pytest.approx(0.0, abs=1e-12)
    assert error.y == pytest.approx(0.0, abs=1e-12)


def test_reaching_nine_tenths_is_ten_percent_short(rig: RigConfig) -> None:
    x, y = 0.0035, 0.0035
    error = picture_error(rig, x, y, pose_reaching(rig, 0.9 * x, 1.2 * y))
    assert error.x == pytest.approx(0.1)
    assert error.y == pytest.approx(-0.2)


def test_a_zero_target_component_has_no_error_per_unit(rig: RigConfig) -> None:
    error = picture_error(rig, 0.0, 0.003, pose_reaching(rig, 0.0, 0.003))
    assert error.x is None and error.y == pytest.approx(0.0, abs=1e-12)


def test_final_pose_averages_the_last_recorded_samples() -> None:
    rows = np.full((30, len(COLUMNS)), np.nan)
    rows[:, Column.theta_rad] = np.arange(30.0)
    rows[:, Column.xoa_m] = 2 * np.arange(30.0)
    rows[-3:, Column.theta_rad] = np.nan  # never read: not part of the average
    measured = final_pose(rows, 10)
    assert measured is not None
    pose, used = measured
    assert used == 10
    assert pose.theta == pytest.approx(np.mean(np.arange(17.0, 27.0)))
    assert pose.xoa == pytest.approx(2 * np.mean(np.arange(17.0, 27.0)))
    assert final_pose(rows[:0]) is None
    short = final_pose(rows[:4])
    assert short is not None and short[1] == 4


def test_reached_is_the_fraction_of_the_planned_travel() -> None:
    assert reached(0.0, -0.08, -0.02, 1e-3) == pytest.approx(0.25)
    assert reached(1.0, 1.0002, 1.0001, 1e-3) is None
