"""Gains from the motor model: the poles they place, their units, and `prctl tune`."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from prctl.config import load_rig, with_plant
from prctl.tune.gains import OMEGA_T, model_gains, with_gains
from tests.unit.cli import one_error_line, prctl


@pytest.mark.parametrize("rig_name", ["prototype", "model"])
def test_the_closed_loop_poles_sit_where_the_method_places_them(rig_name: str) -> None:
    rig = load_rig(rig_name)
    gains = model_gains(rig)
    omega = OMEGA_T / rig.control.period
    for axis in (gains.theta, gains.xoa):
        assert axis.omega == pytest.approx(omega)
        # m s³ + (c + b Kd) s² + b Kp s + b Ki: a triple pole at -omega when Kd > 0;
        # with Kd = 0 the motor's own damping is more, and the poles stay left of it
        poles = np.roots([axis.m, axis.c + axis.b * axis.kd, axis.b * axis.kp, axis.b * axis.ki])
        assert np.all(poles.real < 0)
        if axis.kd > 0:
            assert poles.real == pytest.approx([-omega] * 3, rel=1e-3)
        assert abs(np.prod(poles)) == pytest.approx(omega**3, rel=1e-6)


def test_the_prototypes_gains_match_the_hand_tuned_ones_in_size() -> None:
    rig = load_rig("prototype")
    theta = model_gains(rig).theta
    # the shipped 600 V/rad was tuned on this motor for a faster loop: same order
    assert 0.3 < theta.kp / rig.theta.pid.kp < 1.5
    # a lighter, faster motor (Table C.5 through fewer gears) needs far less gain
    assert model_gains(with_plant(rig, "prototype-a")).theta.kp < theta.kp / 4


def test_with_gains_puts_them_in_the_rig() -> None:
    rig = load_rig("prototype")
    gains = model_gains(rig)
    tuned = with_gains(rig, gains)
    assert tuned.theta.pid.kp == pytest.approx(gains.theta.kp)
    assert tuned.xoa.pid.ki == pytest.approx(gains.xoa.ki)
    assert tuned.theta.motor == rig.theta.motor


def test_tune_prints_current_and_proposed_and_writes_the_rig(tmp_path: Path) -> None:
    out = tmp_path / "rig-a.toml"
    result = prctl("tune", "--rig", "prototype", "--plant", "prototype-a", "--write", out)
    assert result.returncode == 0, result.stderr
    expected = model_gains(with_plant(load_rig("prototype"), "prototype-a"))
    row = next(line for line in result.stdout.splitlines() if line.startswith("theta.pid.kp"))
    assert row.split()[1:] == ["600", "V/rad", f"{expected.theta.kp:.6g}", "V/rad"]
    written = load_rig(str(out))
    assert written.theta.pid.kp == pytest.approx(expected.theta.kp, rel=1e-5)
    assert written.xoa.pid.ki == pytest.approx(expected.xoa.ki, rel=1e-5)
    # the overlay's motor values came along, in the units the file wrote them in
    assert written.theta.motor == with_plant(load_rig("prototype"), "prototype-a").theta.motor
    text = out.read_text()
    assert 'Tc = "0.35 ozf*in"' in text and "Prototype PR manipulator" in text


def test_tune_refuses_a_bad_overlay_and_an_unwritable_file(tmp_path: Path) -> None:
    bad = prctl("tune", "--rig", "prototype", "--plant", "nosuch")
    assert bad.returncode == 2 and "no such plant overlay" in one_error_line(bad)
    target = tmp_path / "file" / "rig.toml"
    (tmp_path / "file").write_text("")
    unwritable = prctl("tune", "--rig", "prototype", "--write", target)
    assert unwritable.returncode == 2 and "--write" in one_error_line(unwritable)
    assert not target.exists()
