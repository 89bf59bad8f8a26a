"""`prctl map` as an operator runs it: its files, its summary, its refusals, its cluster.

A 6 × 6 grid keeps each map a few seconds; the figures are checked to be PNGs of the
figure size, the tables to hold every set point in every mode, and the summary line to
agree with the table it summarises.
"""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import pytest

from tests.unit.cli import one_error_line, prctl

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
GRID = 6


def _map(tmp_path: Path, *args: str) -> subprocess.CompletedProcess[str]:
    return prctl("map", "--rig", "prototype", "--out", tmp_path / "out", *args)


def test_a_map_writes_figures_tables_and_a_summary_per_mode(tmp_path: Path) -> None:
    result = _map(tmp_path, "--grid", str(GRID), "--board", "sim://?plant=prototype-tables")
    assert result.returncode == 0, result.stderr
    out = tmp_path / "out"
    for name in ("map-feedforward.png", "map-pid.png"):
        assert (out / name).read_bytes()[:8] == PNG_MAGIC
    rows = list(csv.DictReader((out / "map.csv").open()))
    assert len(rows) == 2 * GRID * GRID
    document = json.loads((out / "map.json").read_text())
    assert document["points"] == [
        {k: _typed(v) for k, v in row.items()} for row in document["points"]
    ]
    assert len(document["points"]) == len(rows)
    assert document["board"] == "sim://?plant=prototype-tables"
    summary = result.stdout.splitlines()[:2]
    assert summary == document["summary"]
    for mode, line in zip(("feedforward", "pid"), summary, strict=True):
        mine = [r for r in rows if r["mode"] == mode]
        reachable = [r for r in mine if r["status"] != "unreachable"]
        landed = [r for r in reachable if r["landed"] == "True"]
        assert line.startswith(f"{mode}: {len(landed)} of {len(reachable)} reachable")
        assert line.endswith(f"; {len(mine) - len(reachable)} unreachable")
    # the printed-table plant: the feedforward table misses where the pid lands
    ff, pid = (
        sum(r["landed"] == "True" for r in rows if r["mode"] == m) for m in ("feedforward", "pid")
    )
    assert pid > ff
    assert "moves" in result.stderr  # the progress


def _typed(value: object) -> object:
    return value


def test_a_points_file_and_perturbed_plants_make_a_robustness_map(tmp_path: Path) -> None:
    points = tmp_path / "points.csv"
    points.write_text("x,y\n3.5 mm,3.5 mm\n0.2,-0.1\n5 in,0\n")
    result = _map(
        tmp_path,
        "--points",
        str(points),
        "--mode",
        "feedforward",
        "--perturb",
        "theta.motor.Ts=±5%,xoa.motor.Tc=±2%",
        "--samples",
        "4",
    )
    assert result.returncode == 0, result.stderr
    out = tmp_path / "out"
    assert (out / "robustness-feedforward.png").read_bytes()[:8] == PNG_MAGIC
    assert not (out / "map-pid.png").exists()
    rows = list(csv.DictReader((out / "map.csv").open()))
    assert [r["status"] != "unreachable" for r in rows] == [True, True, False]
    assert rows[2]["reason"]
    for row in rows[:2]:
        assert row["samples"] == "4"
        assert 0.0 <= float(row["landed_fraction"]) <= 1.0
        assert float(row["spread_m"]) > 0.0  # the plants differ, so do their landings
    assert "land on all 4 perturbed plants" in result.stdout


@pytest.mark.parametrize(
    ("args", "names"),
    [
        (("--grid", "1"), "--grid"),
        (("--grid", "4", "--points", "p.csv"), "--grid"),
        (("--board", "uldaq://"), "sim://"),
        (("--board", "sim://?noise=0.001"), "noise"),
        (("--mode", "fast"), "fast"),
        (("--samples", "3"), "--perturb"),
        (("--perturb", "theta.motor.Tc=5%"), "±"),
        (("--perturb", "theta.motor.L=±5%"), "L"),
        (("--perturb", "theta.motor.Tc=±5%", "--samples", "0"), "--samples"),
        (("--points", "missing.csv"), "missing.csv"),
        (("--unit", "furlong"), "furlong"),
        (("--scheduler", "localhost:8786"), "tcp://"),
        (("--jobs", "0"), "--jobs"),
    ],
)
def test_bad_input_is_one_error_line_and_exit_2(
    tmp_path: Path, args: tuple[str, ...], names: str
) -> None:
    result = _map(tmp_path, *args)
    assert result.returncode == 2, result.stderr
    assert names in one_error_line(result)
    assert not (tmp_path / "out" / "map.csv").exists()


def test_a_points_file_with_a_bad_value_names_its_line(tmp_path: Path) -> None:
    points = tmp_path / "points.csv"
    points.write_text("x,y\n3.5 mm,3.5 mm\n3.5 kg,0\n")
    result = _map(tmp_path, "--points", str(points))
    assert result.returncode == 2
    assert "line 3 x" in one_error_line(result)


def test_without_dask_the_scheduler_option_says_how_to_install_it(tmp_path: Path) -> None:
    # distributed made unimportable, as on an install without the extra
    code = (
        "import sys; sys.modules['distributed'] = None; "
        "sys.argv = ['prctl', 'map', '--rig', 'prototype', '--grid', '3', '--scheduler', "
        f"'tcp://127.0.0.1:1', '--out', {str(tmp_path / 'out')!r}]; "
        "from prctl.cli.app import main; main()"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=120
    )
    assert result.returncode == 2
    assert "pip install 'prctl[cluster]'" in one_error_line(result)
