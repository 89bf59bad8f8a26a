"""Rig configs: units converted to SI, bad values refused with the key and the file."""

from __future__ import annotations

import os
import tomllib
import warnings
from collections.abc import Callable
from pathlib import Path

import pytest

from prctl.config import ConfigWarning, load_rig, validate_rig, with_plant
from prctl.config_files import resolve_rig, shipped_dir
from prctl.errors import ConfigError
from tests.unit.cli import one_error_line, prctl

OZF_IN = 0.00706155181422604  # N*m, exact from the ounce-force and the inch
INCH = 0.0254


def raw(name: str = "prototype") -> dict[str, object]:
    with (shipped_dir() / f"{name}.toml").open("rb") as fh:
        return tomllib.load(fh)


def test_values_are_converted_to_si() -> None:
    rig = load_rig("prototype")
    assert rig.geometry.l1 == pytest.approx(1.77165 * INCH)
    assert rig.theta.motor.J == pytest.approx(8.3711e-5 * OZF_IN)
    assert rig.theta.motor.Tc == pytest.approx(0.147 * OZF_IN)
    assert rig.xoa.motor.radius == pytest.approx(INCH / 2.988235, rel=1e-7)
    assert rig.xoa.sensor_gain == pytest.approx(0.0655 * INCH)
    assert rig.control.period == pytest.approx(0.01)
    assert rig.control.move_time == pytest.approx(3.6)
    assert rig.daq.amp_gain == 2.0
    assert rig.board == "sim://"
    assert rig.theta.motor.L is None
    assert load_rig("model").theta.motor.L == pytest.approx(6.17e-3)


def test_the_shipped_default_moves_are_the_programs_set_points() -> None:
    # TRQJOHN.C: x = y = 1*(35/25.4)/10 in; TRQ94MAT.M: x = y = 1 in
    prototype, model = load_rig("prototype").move, load_rig("model").move
    assert prototype is not None and model is not None
    set_point = 35 / 25.4 / 10 * INCH
    assert (prototype.x, prototype.y) == pytest.approx((set_point, set_point), rel=1e-12)
    assert (model.x, model.y) == pytest.approx((INCH, INCH), rel=1e-12)


def test_a_rig_without_a_default_move_loads(tmp_path: Path) -> None:
    text = (shipped_dir() / "model.toml").read_text()
    path = tmp_path / "rig.toml"
    path.write_text(text[: text.index("[move]")])
    assert load_rig(str(path)).move is None


def test_the_shipped_configs_are_inside_the_package() -> None:
    import prctl

    package = Path(prctl.__file__).parent
    assert resolve_rig("prototype").is_relative_to(package)
    assert (package / "configs" / "plants" / "prototype-tables.toml").is_file()


def test_rig_names_resolve_through_the_config_dir_first(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    data = (shipped_dir() / "prototype.toml").read_text()
    (tmp_path / "prototype.toml").write_text(data.replace('"Prototype PR', '"Local PR'))
    monkeypatch.setenv("PRCTL_CONFIG_DIR", str(tmp_path))
    assert resolve_rig("prototype") == tmp_path / "prototype.toml"
    assert load_rig("prototype").description.startswith("Local")


def test_unknown_rig_names_the_places_searched() -> None:
    with pytest.raises(ConfigError, match=r"unknown rig 'nope'.*shipped rigs: model, prototype"):
        load_rig("nope")


def _broken(tmp_path: Path, old: str, new: str) -> Path:
    text = (shipped_dir() / "prototype.toml").read_text()
    assert old in text
    path = tmp_path / "broken.toml"
    path.write_text(text.replace(old, new, 1))
    return path


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ('R = "23.25 ohm"', 'R = "23.25 s"', r"theta\.motor\.R: .*wrong dimension.*ohm"),
        (
            'R = "23.25 ohm"',
            'R = "-3 ohm"',
            r"theta\.motor\.R: -3 ohm is outside the allowed range \[0.001, 10000\] ohm",
        ),
        ('R = "23.25 ohm"', "R = 23.25", r"theta\.motor\.R: .*no unit"),
        ('R = "23.25 ohm"', 'R = "23.25 ohmz"', r"theta\.motor\.R: cannot read"),
        (
            "gear_ratio = 420.3",
            "gear_ratio = 0",
            r"gear_ratio: 0 is outside the allowed range \[0.01, 100000\]$",
        ),
        (
            'J = "8.3711e-5 ozf*in*s**2"',
            'J = "0 ozf*in*s**2"',
            r"theta\.motor\.J: 0 kg\*m\*\*2 is outside",
        ),
        ('l1 = "1.77165 in"', 'l1 = "1.77165 in"\nl9 = "1 in"', r"geometry\.l9: unknown key"),
        ('l2 = "0.88 in"\n', "", r"geometry\.l2: missing"),
        ('move_time = "3.6 s"', 'move_time = "3.605 s"', r"control: move_time must be a whole"),
        ('Ts = "0.22437 ozf*in"', 'Ts = "0.1 ozf*in"', r"Ts \(static friction\) must be at least"),
        ('travel = ["-1.0 rad", "1.0 rad"]', 'travel = ["1 rad", "-1 rad"]', r"low < high"),
        ('x = "3.5 mm"', 'x = "3.5 s"', r"move\.x: .*wrong dimension"),
        ('y = "3.5 mm"', "y = 3.5", r"move\.y: .*no unit"),
    ],
)
def test_bad_values_name_the_key_and_the_file(
    tmp_path: Path, old: str, new: str, message: str
) -> None:
    path = _broken(tmp_path, old, new)
    with pytest.raises(ConfigError, match=message) as info:
        load_rig(str(path))
    assert str(path) in str(info.value)
    assert "\n" not in str(info.value)


def test_not_toml_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "bad.toml"
    path.write_text("[geometry\nl1 = 3")
    with pytest.raises(ConfigError, match=r"bad\.toml: not valid TOML"):
        load_rig(str(path))


def test_kt_and_kb_disagreeing_warns_but_loads() -> None:
    data = raw()
    data["theta"]["motor"]["Kt"] = "3.2 ozf*in/A"  # type: ignore[index]
    with pytest.warns(ConfigWarning, match=r"theta\.motor: Kt .* and Kb .* differ by 13%"):
        rig = validate_rig(data, "test.toml")
    assert rig.theta.motor.Kt == pytest.approx(3.2 * OZF_IN)


def test_shipped_configs_load_without_warnings() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for name in ("prototype", "model"):
            rig = load_rig(name)
            for overlay in ("prototype-tables", "model-tables", "prototype-a"):
                with_plant(rig, overlay)


def test_plant_overlay_replaces_motor_values_only() -> None:
    rig = load_rig("prototype")
    plant = with_plant(rig, "prototype-tables")
    assert plant.theta.motor.Tc == pytest.approx(0.1407 * OZF_IN)
    assert plant.theta.motor.Kt == pytest.approx(2.8466 * OZF_IN)
    assert plant.geometry == rig.geometry
    assert plant.theta.sensor_gain == rig.theta.sensor_gain
    assert rig.theta.motor.Tc == pytest.approx(0.147 * OZF_IN)  # the rig is untouched


def test_plant_overlay_may_not_change_the_controller(tmp_path: Path) -> None:
    path = tmp_path / "overlay.toml"
    path.write_text('[control]\nperiod = "5 ms"\n')
    with pytest.raises(ConfigError, match=r"overlay\.toml: control: a plant overlay may only"):
        with_plant(load_rig("prototype"), str(path))
    with pytest.raises(ConfigError, match="no such plant overlay 'nope'; shipped overlays"):
        with_plant(load_rig("prototype"), "nope")


def _dangling(path: Path) -> None:
    path.symlink_to(path.parent / "mount-gone" / "prototype.toml")


def _directory(path: Path) -> None:
    path.mkdir()


def _fifo(path: Path) -> None:
    os.mkfifo(path)


@pytest.mark.parametrize(
    ("make", "why"),
    [
        (_dangling, "is a symbolic link to nothing"),
        (_directory, "is a directory, not a file"),
        (_fifo, "is a FIFO, not a file"),
    ],
)
def test_a_site_config_there_but_unusable_is_refused_not_replaced_by_the_shipped_one(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, make: Callable[[Path], None], why: str
) -> None:
    site = tmp_path / "site"
    site.mkdir()
    make(site / "prototype.toml")
    monkeypatch.setenv("PRCTL_CONFIG_DIR", str(site))
    with pytest.raises(ConfigError, match=why) as refused:
        load_rig("prototype")
    assert str(refused.value).startswith(f"{site / 'prototype.toml'}: ")
    result = prctl("check-config", "prototype", env=os.environ | {"PRCTL_CONFIG_DIR": str(site)})
    assert result.returncode == 2
    assert one_error_line(result).startswith(f"error: {site / 'prototype.toml'}: ")


def test_a_site_config_dir_that_is_not_there_falls_through(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("PRCTL_CONFIG_DIR", str(tmp_path / "absent"))
    assert resolve_rig("prototype") == shipped_dir() / "prototype.toml"
