"""`prctl plot` end to end on a synthetic record, and its one-line refusal of a non-run."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from prctl.cli.app import app, main
from tests.synthrun import MakeRun


def test_plot_writes_figures_where_it_says(make_run: MakeRun, tmp_path: Path) -> None:
    run = make_run()
    out = tmp_path / "elsewhere"
    result = CliRunner().invoke(app, ["plot", str(run), "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert result.output.strip().splitlines()[-1] == str(out / "index.html")
    assert sorted(p.name for p in out.iterdir()) == [
        "index.html",
        "joints.png",
        "loopback.png",
        "path.png",
        "timing.png",
    ]
    assert not (run / "figures").exists()


@pytest.mark.parametrize(
    ("remove", "expected"), [(None, "no such run directory"), ("samples.csv", "no samples.csv")]
)
def test_a_bad_run_dir_exits_2_with_one_line(
    make_run: MakeRun,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
    remove: str | None,
    expected: str,
) -> None:
    run = tmp_path / "not-a-run"
    if remove is not None:
        run = make_run()
        (run / remove).unlink()
    monkeypatch.setattr(sys, "argv", ["prctl", "plot", str(run)])
    with pytest.raises(SystemExit) as caught:
        main()
    assert caught.value.code == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1
    assert err.startswith(f"error: {run}: ")
    assert expected in err


def test_plot_shows_lengths_in_the_unit_asked_for(make_run: MakeRun) -> None:
    run = make_run()
    result = CliRunner().invoke(app, ["plot", str(run), "--length-unit", "mm"])
    assert result.exit_code == 0, result.output
    assert "<td>3.500 mm</td>" in (run / "figures" / "index.html").read_text()


@pytest.mark.parametrize("unit", ["s", "furlongz", "2*3 in"])
def test_a_bad_length_unit_is_refused_before_anything_is_drawn(
    make_run: MakeRun,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
    unit: str,
) -> None:
    run = make_run()
    monkeypatch.setattr(sys, "argv", ["prctl", "plot", str(run), "--length-unit", unit])
    with pytest.raises(SystemExit) as caught:
        main()
    assert caught.value.code == 2
    (line,) = capsys.readouterr().err.splitlines()
    assert (
        line
        == f"error: --length-unit: {unit!r} is not a length unit; give one such as in, mm, cm or m"
    )
    assert not (run / "figures").exists()


@pytest.mark.parametrize("backend", ["nonesuch", "TkAgg", ""])
def test_the_figures_are_drawn_off_screen_whatever_mplbackend_says(
    make_run: MakeRun, tmp_path: Path, backend: str
) -> None:
    run = make_run()
    out = tmp_path / "figures"
    env = os.environ | {"MPLBACKEND": backend, "DISPLAY": ""}
    result = subprocess.run(
        [sys.executable, "-m", "prctl", "plot", str(run), "--out", str(out)],
        capture_output=True,
        text=True,
        env=env,
        timeout=120,
        check=False,
    )
    assert result.returncode == 0, result.stderr
    assert result.stderr == ""
    assert (out / "joints.png").read_bytes().startswith(b"\x89PNG")
