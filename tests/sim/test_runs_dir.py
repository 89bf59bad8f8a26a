"""A runs dir a move could not record into is refused before the board opens (exit 2)."""

from __future__ import annotations

from pathlib import Path

import pytest

from prctl.errors import ConfigError
from prctl.records.writer import check_runs_dir
from tests.sim.runs import run_cli
from tests.tmpfs import tmpfs
from tests.unit.cli import one_error_line, prctl

#: whole moves through the command line
pytestmark = pytest.mark.slow


def refused(runs: Path) -> str:
    """`prctl run` into `runs`: exit 2, one line, nothing measured or printed."""
    result, run_dir = run_cli(runs, "--virtual-time")
    assert result.returncode == 2, result.stderr
    assert run_dir is None
    assert result.stdout == ""  # not even "measuring the start pose"
    return one_error_line(result)


def test_a_runs_dir_that_is_a_file(tmp_path: Path) -> None:
    (tmp_path / "runs").write_text("not a directory")
    assert "is not a directory" in refused(tmp_path / "runs")
    assert "cannot be made" in refused(tmp_path / "runs" / "below")


def test_a_read_only_runs_dir(tmp_path: Path) -> None:
    with tmpfs(tmp_path / "ro", "1m", read_only=True) as mounted:
        assert "is not writable (Read-only file system)" in refused(mounted)
        assert "cannot be made (Read-only file system)" in refused(mounted / "runs")


def test_a_runs_dir_too_deep_for_the_paths_of_a_run(tmp_path: Path) -> None:
    # short enough to be a path itself (with a writer's temporary name: the check of
    # every output path), too long for the run directory and the legacy files below it
    deep = tmp_path
    while len(str(deep)) < 3800:
        deep /= "d" * 200
    deep /= "d" * (4060 - len(str(deep)) - 1)
    assert len(str(deep)) == 4060
    assert "give a shorter --runs-dir" in refused(deep)


def test_a_run_directory_name_over_name_max(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # Every local file system here allows 255 bytes, more than a valid rig name needs,
    # so the limit is lowered to the one minix's v1 layout has.
    def name_max_14(_path: object, name: str) -> int:
        return 14 if name == "PC_NAME_MAX" else 4096

    monkeypatch.setattr("os.pathconf", name_max_14)
    with pytest.raises(ConfigError, match="over this file system's 14; shorten the rig's name"):
        check_runs_dir(tmp_path, "prototype")


def test_the_service_checks_its_runs_dir_at_start(tmp_path: Path) -> None:
    (tmp_path / "runs").write_text("not a directory")
    result = prctl(
        "serve", "--rig", "model", "--socket", tmp_path / "s.sock", "--runs-dir", tmp_path / "runs"
    )
    assert result.returncode == 2
    assert "is not a directory" in one_error_line(result)
    assert not (tmp_path / "s.sock").exists()
