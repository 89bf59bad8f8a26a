"""Output paths a command cannot use are refused in one line before anything runs or is
written (exit 2); a disk that fills while writing is a fault in one line (exit 1), and
leaves no half-written file behind."""

from __future__ import annotations

import os
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

from prctl.cli.app import main
from tests.synthrun import MakeRun
from tests.tmpfs import fill, tmpfs
from tests.unit.cli import one_error_line

LONG = "a" * 300
HUGE = "a" * 65536


def _prctl(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str], *args: str | Path
) -> tuple[int, str]:
    """`prctl ARGS` in this process: its exit code and its one stderr line."""
    monkeypatch.setattr(sys, "argv", ["prctl", *map(str, args)])
    with pytest.raises(SystemExit) as caught:
        main()
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 1, lines
    assert lines[0].startswith("error: "), lines
    assert isinstance(caught.value.code, int)
    return caught.value.code, lines[0]


def _fifo(where: Path) -> Path:
    os.mkfifo(where)
    return where


def test_tune_write_refuses_a_fifo_and_a_symlink_to_one(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    fifo = _fifo(tmp_path / "node.toml")
    link = tmp_path / "link.toml"
    link.symlink_to(fifo)
    for target in (fifo, link):
        code, line = _prctl(monkeypatch, capsys, "tune", "--rig", "prototype", "--write", target)
        assert code == 2
        assert f"--write: {target} exists and is not a regular file" in line
    assert fifo.is_fifo() and link.is_symlink()


def test_tune_write_must_name_a_toml_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    target = tmp_path / "gains.txt"
    code, line = _prctl(monkeypatch, capsys, "tune", "--rig", "prototype", "--write", target)
    assert (code, line) == (2, f"error: --write: {str(target)!r} is not a .toml file name")
    assert not target.exists()


def test_tune_write_replaces_a_regular_file_whole(tmp_path: Path) -> None:
    from tests.unit.cli import prctl

    target = tmp_path / "rig.toml"
    target.write_text("old\n")
    result = prctl("tune", "--rig", "prototype", "--write", target)
    assert result.returncode == 0, result.stderr
    assert target.read_text().startswith("# Written by prctl tune")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rig.toml"]


def test_identify_write_refuses_a_fifo_before_the_experiment(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    fifo = _fifo(tmp_path / "rig.toml")
    runs = tmp_path / "runs"
    code, line = _prctl(
        monkeypatch, capsys, "identify", "--rig", "prototype", "--write", fifo,
        "--yes", "--virtual-time", "--runs-dir", runs,
    )  # fmt: skip
    assert code == 2
    assert "exists and is not a regular file" in line
    assert not runs.exists()


@pytest.mark.parametrize(
    ("out", "said"),
    [
        ("/etc/passwd", "/etc/passwd exists and is not a directory"),
        ("/dev/null", "/dev/null exists and is not a directory"),
        ("/proc/x", "cannot write /proc/x: No such file or directory; give a writable path"),
        (f"/tmp/{LONG}", "is longer than a file name can be (255 bytes)"),
        ("", "the path '' is empty"),
        ("a\nb", "holds a control character"),
    ],
)
def test_plan_out_a_path_it_cannot_use_is_refused_in_one_line(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str], out: str, said: str
) -> None:
    code, line = _prctl(monkeypatch, capsys, "plan", "--rig", "prototype", "--out", out)
    assert code == 2
    assert line.startswith("error: --out: ")
    assert said in line


@pytest.mark.parametrize("option", ["--runs-dir", "--board"])
def test_run_refuses_an_empty_runs_dir_or_board(
    option: str, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    args = ("run", "--rig", "prototype", "--yes", "--virtual-time", option, "")
    code, line = _prctl(monkeypatch, capsys, *args)
    assert code == 2
    assert "''" in line


@pytest.mark.parametrize(
    "args",
    [
        ("check-config", HUGE),
        ("zero", "--rig", HUGE),
        ("tune", "--rig", "prototype", "--plant", HUGE),
        ("tune", "--rig", "prototype", "--write", f"{LONG}.toml"),
    ],
)
def test_a_name_too_long_for_a_file_is_refused_in_one_line(
    args: tuple[str, ...], monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    code, line = _prctl(monkeypatch, capsys, *args)
    assert code == 2
    assert len(line) < 400


def test_plot_out_a_long_name_is_refused_before_the_record_is_read(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    code, line = _prctl(monkeypatch, capsys, "plot", tmp_path / "no-run", "--out", LONG)
    assert code == 2
    assert line.startswith("error: --out: ")


def test_compare_refuses_a_plant_name_too_long_for_a_file(
    make_run: MakeRun, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    code, line = _prctl(monkeypatch, capsys, "compare", make_run(), "--plant", HUGE)
    assert code == 2
    assert "no such plant overlay" in line


def _leftovers(disk: Path) -> list[str]:
    """Files left on the full disk besides its filler: none, not even empty ones."""
    return sorted(p.name for p in disk.rglob("*") if p.is_file() and p.name != "filler")


def test_a_full_disk_under_plan_plot_and_compare_is_one_line_and_exit_1(
    make_run: MakeRun,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    run = make_run()
    with tmpfs(tmp_path / "disk", "1m") as disk:
        fill(disk)
        for args in (
            ("plan", "--rig", "prototype", "--out", disk / "plan"),
            ("plot", run, "--out", disk / "figures"),
            ("compare", run, "--out", disk / "compare"),
        ):
            code, line = _prctl(monkeypatch, capsys, *args)
            assert code == 1
            assert "No space left on device; free space or fix the disk, then retry" in line
        assert _leftovers(disk) == []


def test_a_disk_failing_where_no_command_expects_it_is_one_line_and_exit_1(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    from tests.synthrun import synthesise_run

    with tmpfs(tmp_path / "disk", "1m") as disk:
        run = synthesise_run(disk / "run")
        fill(disk)  # no room for the record's identify.json and figures
        args = ("identify", "--rig", "prototype", "--from", run, "--write", tmp_path / "id.toml")
        code, line = _prctl(monkeypatch, capsys, *args)
        assert not (run / "identify.json").exists()  # not even an empty one
    assert code == 1
    assert line == (
        f"error: cannot write {run / 'figures' / 'identify-theta.png'}: No space left on "
        "device; free space or fix the disk, then retry"
    )
    assert not (tmp_path / "id.toml").exists()


def test_a_path_longer_than_the_system_allows_is_refused_before_any_work(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    target = tmp_path.joinpath(*["d" * 200] * 21, "gains.toml")  # every name a legal one
    code, line = _prctl(monkeypatch, capsys, "tune", "--rig", "prototype", "--write", target)
    assert code == 2
    assert line.startswith(f"error: --write: the path '{str(tmp_path)[:20]}")
    assert "is longer than a path can be (4096 bytes" in line
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    "args",
    [
        ("plan", "--rig", "prototype", "--out", "out"),
        ("tune", "--rig", "prototype", "--write", "g.toml"),
    ],
)
def test_a_relative_path_from_a_deleted_working_directory_is_refused_in_one_line(
    tmp_path: Path, args: tuple[str, ...]
) -> None:
    gone = tmp_path / "gone"
    gone.mkdir()
    command = " ".join(shlex.quote(a) for a in (sys.executable, "-m", "prctl", *args))
    result = subprocess.run(
        [
            "sh",
            "-c",
            f"cd {shlex.quote(str(gone))} && rmdir {shlex.quote(str(gone))} && exec {command}",
        ],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert result.returncode == 2, result.stderr
    option, name = args[-2:]
    assert one_error_line(result) == (
        f"error: {option}: the path {name!r} is relative to a working directory that was "
        "deleted; give an absolute path, or cd to a directory that exists"
    )


def test_a_long_name_still_has_room_for_its_temporary_file(tmp_path: Path) -> None:
    from tests.unit.cli import prctl

    target = tmp_path / ("g" * (255 - len(".toml")) + ".toml")
    result = prctl("tune", "--rig", "prototype", "--write", target)
    assert result.returncode == 0, result.stderr
    assert [p.name for p in tmp_path.iterdir()] == [target.name]
