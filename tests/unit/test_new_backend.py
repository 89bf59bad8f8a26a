"""A new board backend is one package and one line in the registry's table: `toy://`
(tests/unit/toy_backend.py), registered from here alone, gets its URL checked by
`check-config` and `run` before anything opens, a move on it, and its line in
`prctl boards`, with no other edit."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from prctl.boards.paced import NO_PACER
from tests.unit import toy_backend
from tests.unit.cli import one_error_line, rig_with_board

ROOT = Path(__file__).resolve().parents[2]


def prctl(*args: str | Path, toy: bool = True) -> subprocess.CompletedProcess[str]:
    """`prctl ARGS` in a child whose registry has `toy://`, by one entry of its table."""
    register = f"registry.BACKENDS['toy'] = {toy_backend.__name__!r}\n" if toy else ""
    code = (
        "import sys\n"
        f"sys.path.insert(0, {str(ROOT)!r})\n"
        "from prctl.boards import registry\n"
        f"{register}"
        f"sys.argv = ['prctl', *{[str(a) for a in args]!r}]\n"
        "from prctl.cli.app import main\n"
        "main()\n"
    )
    return subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        timeout=120,
        stdin=subprocess.DEVNULL,
    )


def test_without_its_registry_line_the_scheme_is_unknown(tmp_path: Path) -> None:
    result = prctl("check-config", rig_with_board(tmp_path, "toy://"), toy=False)
    assert result.returncode == 2, result.stderr
    assert "unknown scheme 'toy'; expected one of sim://, uldaq://, serial://" in one_error_line(
        result
    )


def test_an_unknown_option_is_refused_with_its_form(tmp_path: Path) -> None:
    runs = tmp_path / "runs"
    result = prctl(
        "run", "--rig", "prototype", "--board", "toy://?seed=1", "--yes", "--runs-dir", runs
    )
    assert result.returncode == 2, result.stderr
    assert one_error_line(result) == (
        f"error: board URL 'toy://?seed=1': unknown option 'seed'; expected {toy_backend.FORM}"
    )
    assert not runs.exists()


def test_check_config_checks_its_url_as_the_backend_says(tmp_path: Path) -> None:
    good = prctl("check-config", rig_with_board(tmp_path, "toy://?start=0.05"))
    assert good.returncode == 0, good.stderr
    assert "toy://?start=0.05" in good.stdout
    bad = prctl("check-config", rig_with_board(tmp_path, "toy://?start=9"))
    assert bad.returncode == 2, bad.stderr
    line = one_error_line(bad)
    said = "error: board URL 'toy://?start=9': start theta = 9 rad is outside the travel limits"
    assert line.startswith(said), line
    assert line.endswith(f"; expected {toy_backend.FORM}"), line


def test_run_refuses_a_url_its_check_refuses_before_opening(tmp_path: Path) -> None:
    runs = tmp_path / "runs"
    result = prctl(
        "run", "--rig", "prototype", "--board", "toy://here", "--yes", "--runs-dir", runs
    )
    assert result.returncode == 2, result.stderr
    assert "toy:// takes no path" in one_error_line(result)
    assert not runs.exists()


def test_run_moves_on_it_in_virtual_time(tmp_path: Path) -> None:
    runs = tmp_path / "runs"
    url = "toy://?start=0.05"
    result = prctl(
        *("run", "--rig", "prototype", "--board", url, "--virtual-time", "--yes"),
        *("--runs-dir", runs),
    )
    assert result.returncode == 0, result.stderr
    (run_dir,) = runs.iterdir()
    meta = json.loads((run_dir / "meta.json").read_text())
    assert meta["status"] == "completed"
    assert meta["board"] == url
    assert meta["board_info"]["backend"] == "toy"
    assert abs(meta["start"]["theta_rad"] - 0.05) < 1e-3  # the toy's own option took
    assert f"board {url} (simulated)" in result.stdout  # its capabilities, not its name


def test_boards_lists_it_after_the_shipped_backends() -> None:
    result = prctl("boards", "--json")
    assert result.returncode == 0, result.stderr
    listing = json.loads(result.stdout)
    assert listing[0]["kind"] == "sim"
    assert listing[-1] == {
        "kind": "toy",
        "url": "toy://",
        "description": f"{toy_backend.DESCRIPTION}, for rig prototype",
        "problem": None,
        "cannot_pace": NO_PACER,  # a backend that says nothing of pacing cannot pace
    }
    assert [e["kind"] for e in listing[:-1]] == [
        e["kind"] for e in json.loads(prctl("boards", "--json", toy=False).stdout)
    ]
