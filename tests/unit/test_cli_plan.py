"""`prctl plan` and `prctl check-config` as §9 specifies them, errors included."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from prctl.config import load_rig
from prctl.config_files import shipped_dir
from prctl.plan.moveplan import plan_table
from prctl.plan.planner import Pose
from prctl.records.legacy import METRE_PER_INCH, TABLE_FILES
from prctl.records.tablefile import read_table_csv
from tests.unit.cli import one_error_line, prctl


def test_plan_writes_the_table_and_the_eight_legacy_files(tmp_path: Path) -> None:
    out = tmp_path / "plan"
    result = prctl("plan", "--rig", "prototype", "--x", "0.1378", "--y", "3.5mm", "--out", out)
    assert result.returncode == 0, result.stderr
    assert str(out) in result.stdout
    assert sorted(p.name for p in (out / "legacy").iterdir()) == sorted(TABLE_FILES)
    rig = load_rig("prototype")
    expected = plan_table(rig, Pose(0.0, rig.geometry.xoa_home), 0.1378 * METRE_PER_INCH, 3.5e-3)
    cols = read_table_csv(out / "table.csv")
    np.testing.assert_allclose(cols["theta_rad"], expected.trajectory.theta, rtol=1e-9)
    np.testing.assert_allclose(cols["ao1_v"], expected.xoa.dac, rtol=1e-9, atol=1e-12)
    # legacy files: thesis units, %f, one value a line, N + 1 lines
    posx = (out / "legacy" / "posx.txt").read_text().splitlines()
    assert len(posx) == 361
    assert posx[0] == f"{rig.geometry.xoa_home / METRE_PER_INCH:f}"
    uth = np.loadtxt(out / "legacy" / "uth.txt")
    np.testing.assert_allclose(uth, expected.theta.u, atol=5e-7)


def test_plan_from_a_given_start_pose(tmp_path: Path) -> None:
    out = tmp_path / "p"
    result = prctl(
        "plan", "--rig", "model", "--x", "1", "--y", "1", "--from-theta", "3deg",
        "--from-xoa", "11in", "--move-time", "1500ms", "--out", out,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    cols = read_table_csv(out / "table.csv")
    assert cols["theta_rad"][0] == pytest.approx(np.deg2rad(3.0))
    assert cols["xoa_m"][0] == pytest.approx(11 * METRE_PER_INCH)
    assert cols["t_s"][-1] == pytest.approx(1.5)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--x", "0.1", "--y", "3"], r"out of reach.*choose a smaller \|y\|"),
        (["--x", "-2", "--y", "0.1"], r"xoa to .* outside the travel limits"),
        (["--x", "0.1", "--y", "0.1", "--from-xoa", "9in"], r"start xoa .* outside the travel"),
        (["--x", "3 s", "--y", "0.1"], r"--x: '3 s' has the wrong dimension"),
        (["--x", "0.1", "--y", "0.1", "--move-time", "1.234"], r"not a whole number"),
    ],
)
def test_plan_refuses_bad_moves_with_one_line(
    tmp_path: Path, args: list[str], message: str
) -> None:
    out = tmp_path / "never"
    result = prctl("plan", "--rig", "prototype", *args, "--out", out)
    assert result.returncode == 2
    assert re.search(message, one_error_line(result))
    assert not out.exists()


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("broken", r"not valid TOML"),
        ('R = "23.25 ohm"', r"theta\.motor\.R: .*wrong dimension"),
        ("extra", r"unknown key"),
    ],
)
def test_bad_configs_exit_2_with_a_clear_line(tmp_path: Path, text: str, message: str) -> None:
    good = (shipped_dir() / "prototype.toml").read_text()
    if text == "broken":
        bad = good.replace("[geometry]", "[geometry", 1)
    elif text == "extra":
        bad = good.replace("[control]", "[control]\nperiodd = 3", 1)
    else:
        bad = good.replace(text, 'R = "23.25 kg"', 1)
    path = tmp_path / "rig.toml"
    path.write_text(bad)
    plan: list[str | Path] = [
        "plan",
        "--rig",
        path,
        "--x",
        "0",
        "--y",
        "0",
        "--out",
        tmp_path / "o",
    ]
    commands: list[list[str | Path]] = [["check-config", path], plan]
    for args in commands:
        result = prctl(*args)
        assert result.returncode == 2, result.stderr
        line = one_error_line(result)
        assert re.search(message, line), line
        assert str(path) in line


def test_check_config_prints_a_readable_table() -> None:
    result = prctl("check-config", "prototype")
    assert result.returncode == 0, result.stderr
    for needle in ("tau_m", "34.36 ms", "0.07921 A", "2.83246 ozf*in/A", "sim://"):
        assert needle in result.stdout
    # SI without the conversion's noise; a value in the same unit shown once
    assert "│ 0.045 m " in result.stdout and "0.0449999" not in result.stdout
    assert "23.25 ohm " in result.stdout and "(23.25 ohm)" not in result.stdout


def test_help_does_not_import_numpy_pint_or_backends() -> None:
    code = (
        "import sys\n"
        "from prctl.cli.app import app\n"
        "try:\n    app(['--help'])\nexcept SystemExit:\n    pass\n"
        "heavy = [m for m in ('numpy', 'pint', 'pydantic', 'uldaq', 'serial', 'matplotlib')"
        " if m in sys.modules]\n"
        "print('HEAVY', heavy)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert "HEAVY []" in out.stdout, out.stdout[-500:]


def test_every_command_has_help() -> None:
    from prctl.cli.app import app

    names = [str(c.name) for c in app.registered_commands]
    assert {"plan", "check-config"} <= set(names)
    for name in names:
        result = prctl(name, "--help")
        assert result.returncode == 0, result.stderr
        assert "Usage" in result.stdout


def _files(directory: Path) -> dict[str, bytes]:
    return {
        str(p.relative_to(directory)): p.read_bytes() for p in directory.rglob("*") if p.is_file()
    }


def test_plan_without_x_and_y_is_the_rigs_default_move(tmp_path: Path) -> None:
    default = prctl("plan", "--rig", "model", "--out", tmp_path / "default")
    given = prctl("plan", "--rig", "model", "--x", "1", "--y", "1", "--out", tmp_path / "given")
    assert default.returncode == 0, default.stderr
    assert given.returncode == 0, given.stderr
    files = _files(tmp_path / "default")
    assert "table.csv" in files and len(files) == 1 + len(TABLE_FILES)
    assert files == _files(tmp_path / "given")
    said = "target: picture point x 1 in, y 1 in (25.400 mm, 25.400 mm; the rig's default move)"
    assert said in default.stdout
    assert "; as given)" in given.stdout


@pytest.mark.parametrize(("args", "missing"), [(["--x", "1"], "--y"), (["--y", "1"], "--x")])
def test_plan_refuses_one_coordinate_alone(tmp_path: Path, args: list[str], missing: str) -> None:
    out = tmp_path / "never"
    result = prctl("plan", "--rig", "model", *args, "--out", out)
    assert result.returncode == 2
    line = one_error_line(result)
    assert line.startswith(f"error: {missing}: missing while") and "give both" in line
    assert not out.exists()


def test_plan_without_a_default_move_asks_for_x_and_y(tmp_path: Path) -> None:
    text = (shipped_dir() / "prototype.toml").read_text()
    path = tmp_path / "rig.toml"
    path.write_text(text[: text.index("[move]")])
    result = prctl("plan", "--rig", path, "--out", tmp_path / "never")
    assert result.returncode == 2
    line = one_error_line(result)
    assert "names no default move; give --x and --y, or add a [move] table" in line
    assert str(path) in line
    assert not (tmp_path / "never").exists()
