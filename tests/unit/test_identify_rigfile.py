"""The rig-file writer: the rig's own text with chosen keys replaced in their units."""

from __future__ import annotations

import tomllib
from pathlib import Path

import pytest

from prctl.config import load_rig
from prctl.config_files import shipped_dir
from prctl.errors import ConfigError
from prctl.identify.rigfile import Replacement, replace_keys, write_rig
from tests.unit.cli import prctl

OZF_IN = 0.0070615518  # N m


@pytest.fixture(scope="module")
def shipped() -> str:
    return (shipped_dir() / "prototype.toml").read_text()


def test_a_replaced_line_keeps_its_unit_and_every_other_line(shipped: str) -> None:
    text = replace_keys(
        shipped, {"theta.motor.Tc": Replacement(0.15 * OZF_IN, "N*m", "identified", 1e-6)}
    )
    old, new = shipped.splitlines(), text.splitlines()
    changed = [(a, b) for a, b in zip(old, new, strict=True) if a != b]
    assert changed == [
        (
            'Tc = "0.147 ozf*in"              # Fc_th',
            'Tc = "0.15 ozf*in"  # identified, ± 0.00014 (1 sigma)',
        )
    ]
    # the same key name in another table is left alone
    assert tomllib.loads(text)["xoa"]["motor"]["Tc"] == "0.237 ozf*in"


def test_missing_keys_and_tables_are_added(shipped: str) -> None:
    text = replace_keys(
        shipped,
        {
            "theta.motor.L": Replacement(2e-3, "H"),
            "theta.pid.kp": Replacement(700.0, "V/rad", "tuned"),
            "xoa.motor.gear_ratio": Replacement(127.78, ""),
            "extra.thing": Replacement(1.5, ""),
        },
    )
    data = tomllib.loads(text)
    assert data["theta"]["motor"]["L"] == "0.002 H"
    assert data["theta"]["pid"]["kp"] == "700 V/rad"
    assert data["xoa"]["motor"]["gear_ratio"] == 127.78
    assert data["extra"] == {"thing": 1.5}
    # the added key sits in its own table, before the next one starts
    lines = text.splitlines()
    assert lines.index('L = "0.002 H"') < lines.index("[theta.pid]")


def test_the_written_rig_loads_and_passes_check_config(tmp_path: Path) -> None:
    rig = load_rig("prototype")
    out = tmp_path / "rigs" / "mine.toml"
    header = ["mine.toml: a test", "", "second paragraph"]
    written = write_rig(rig, {"xoa.motor.J": Replacement(6e-7, "kg*m**2")}, header, out)
    assert written.xoa.motor.J == pytest.approx(6e-7, rel=1e-5)
    assert out.read_text().startswith("# mine.toml: a test\n#\n# second paragraph\n")
    assert load_rig(str(out)).xoa.motor.J == pytest.approx(6e-7, rel=1e-5)
    result = prctl("check-config", out)
    assert result.returncode == 0, result.stderr


def test_a_result_the_config_refuses_is_not_written(tmp_path: Path) -> None:
    rig = load_rig("prototype")
    out = tmp_path / "bad.toml"
    with pytest.raises(ConfigError, match=r"Ts \(static friction\) must be at least Tc"):
        write_rig(rig, {"theta.motor.Ts": Replacement(1e-4, "N*m")}, [], out)
    assert list(tmp_path.iterdir()) == []
