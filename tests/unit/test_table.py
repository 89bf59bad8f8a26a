"""The shipped configs reproduce TRQJOHN.C's (prototype) and TRQ94MAT.M's (model) tables."""

from __future__ import annotations

import math

import numpy as np
import pytest

from prctl.config import RigConfig, load_rig
from prctl.errors import ConfigError
from prctl.plan.inverse_model import CommandTable, compute_table
from prctl.plan.moveplan import home_pose, plan_table
from prctl.plan.planner import Pose
from prctl.records.legacy import METRE_PER_INCH
from tests.unit.thesis import MODEL, PROTOTYPE, ThesisRig, thesis_table

IN = METRE_PER_INCH
# TRQJOHN.C's set point: float x = 1*(35/25.4)/10 in
X_PROTO = 35 / 25.4 / 10
SAMPLES = [0, 1, 2, 3, 4, 5, 180, 359, 360]  # start, stiction pulse, mid-move, last


def _printed(v: float) -> float:
    """What TRQJOHN.C's `%f` wrote."""
    return float(f"{v:f}")


def _compare(
    rig: RigConfig, thesis: ThesisRig, x_in: float, y_in: float, start: Pose
) -> tuple[CommandTable, dict[str, list[float]]]:
    table = plan_table(rig, start, x_in * IN, y_in * IN)
    ref = thesis_table(thesis, x_in, y_in, start.theta, start.xoa / IN)
    ours = {
        "posth": table.trajectory.theta,
        "posx": table.trajectory.xoa / IN,
        "velth": table.theta.w,
        "velx": table.xoa.w,
        "ath": table.theta.alpha,
        "ax": table.xoa.alpha,
        "uth": table.theta.u,
        "ux": table.xoa.u,
    }
    assert len(table.trajectory.t) == len(ref["posth"]) == 361
    for name, values in ours.items():
        for k in SAMPLES:
            # the printed precision of %f is 1e-6; accelerations are differences of
            # differences (/dt^2 = 1e4) of parameters printed to 5-6 digits, so compare
            # them relative to their scale
            scale = max(1.0, float(np.max(np.abs(ref[name]))))
            assert _printed(values[k]) == pytest.approx(_printed(ref[name][k]), abs=2e-6 * scale), (
                f"{name}[{k}]"
            )
    return table, ref


@pytest.mark.parametrize(
    "start_in",
    [(0.0, 3.34645), (0.05, 3.40), (-0.12, 3.20)],
    ids=["home", "off-home", "negative-theta"],
)
def test_prototype_reproduces_trqjohn(start_in: tuple[float, float]) -> None:
    rig = load_rig("prototype")
    start = Pose(theta=start_in[0], xoa=start_in[1] * IN)
    table, ref = _compare(rig, PROTOTYPE, X_PROTO, X_PROTO, start)
    # the table ends on the goal: the picture point under the camera
    tr = table.trajectory
    assert tr.x_sp[-1] == pytest.approx(rig.geometry.x_camera, abs=1e-12)
    assert tr.y_sp[-1] == pytest.approx(0.0, abs=1e-12)
    # the stiction pulse: 4 samples carry (Ts - Tc) R/Kt on top of the Coulomb term
    m = PROTOTYPE.theta
    pulse = (m.Fs - m.Fc) * m.R / m.Kt
    k = 3
    without = ref["uth"][k] - math.copysign(pulse, ref["velth"][k])
    assert table.theta.u[k] - without == pytest.approx(math.copysign(pulse, ref["velth"][k]))
    assert abs(table.theta.u[4] - ref["uth"][4]) < 1e-9


@pytest.mark.parametrize("start_in", [(0.0, 10.7), (0.1, 11.5)], ids=["home", "off-home"])
def test_model_reproduces_trq94mat(start_in: tuple[float, float]) -> None:
    rig = load_rig("model")
    _compare(rig, MODEL, 1.0, 1.0, Pose(theta=start_in[0], xoa=start_in[1] * IN))


def test_first_sample_is_at_rest_and_dac_is_half_the_motor_volts() -> None:
    rig = load_rig("prototype")
    table = plan_table(rig, home_pose(rig), X_PROTO * IN, X_PROTO * IN)
    # sgn(0) = 0: no friction term on the first sample
    assert table.theta.u[0] == 0.0
    assert table.xoa.u[0] == 0.0
    np.testing.assert_allclose(table.theta.dac, table.theta.u / 2.0)
    np.testing.assert_allclose(table.xoa.dac, table.xoa.u / 2.0)
    assert table.clipped == 0


def test_dac_is_clipped_and_counted() -> None:
    rig = load_rig("prototype")
    # a fast move: accelerations beyond what +-5 V at the D/A can ask for
    table = plan_table(rig, home_pose(rig), X_PROTO * IN, X_PROTO * IN, move_time=0.2)
    assert table.clipped > 0
    for axis in (table.theta, table.xoa):
        assert np.all(np.abs(axis.dac) <= 5.0)
        over = np.abs(axis.u / 2.0) > 5.0
        assert axis.clipped == int(np.count_nonzero(over))
        np.testing.assert_array_equal(axis.dac[over], np.sign(axis.u[over]) * 5.0)


def test_move_time_must_be_whole_periods() -> None:
    rig = load_rig("prototype")
    with pytest.raises(ConfigError, match="whole number"):
        plan_table(rig, home_pose(rig), 0.001, 0.001, move_time=1.234)


def test_coupled_feedforward_adds_the_reflected_link_loads() -> None:
    rig = load_rig("model")
    start = home_pose(rig)
    plain = plan_table(rig, start, IN, IN)
    coupled = compute_table(rig, plain.trajectory, coupled=True)
    tr = plain.trajectory
    g = rig.geometry
    k = 10
    tau = (g.m2 * g.l2**2 + g.m3 * g.l1**2 + g.izz2) * tr.theta_a[k] - (
        g.m2 * g.l2 + g.m3 * g.l1
    ) * math.sin(tr.theta[k]) * tr.xoa_a[k]
    m = rig.theta.motor
    assert coupled.theta.u[k] - plain.theta.u[k] == pytest.approx(
        tau / m.gear_ratio * m.R / m.Kt, rel=1e-9
    )
    # through these gear ratios the link dynamics are negligible (seed A.14)
    assert np.max(np.abs(coupled.theta.u - plain.theta.u)) < 0.01 * np.max(np.abs(plain.theta.u))
