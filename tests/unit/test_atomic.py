"""Writers in a directory others may write: a planted link is never written through.

The run directories are group-writable (systemd/README.md): another operator can plant
any name beside an output, so the temporary file is new and exclusive, and a target
that is a symbolic link is refused.
"""

from __future__ import annotations

import errno
import os
import re
import stat
from pathlib import Path
from typing import BinaryIO

import pytest

from prctl.atomic import write_atomic, write_bytes_atomic, write_text_atomic
from prctl.errors import ConfigError
from prctl.records.buffer import SampleBuffer
from prctl.records.writer import ReservedJson, SampleWriter, json_bytes
from tests.synthrun import MakeRun
from tests.unit.cli import one_error_line, prctl


def _victim(tmp_path: Path) -> Path:
    victim = tmp_path / "elsewhere" / "precious.txt"
    victim.parent.mkdir()
    victim.write_text("precious\n")
    return victim


def test_tune_write_does_not_follow_a_link_planted_at_the_temporary_name(tmp_path: Path) -> None:
    victim = _victim(tmp_path)
    shared = tmp_path / "shared"
    shared.mkdir()
    (shared / ".gains.toml.partial").symlink_to(victim)
    result = prctl("tune", "--rig", "prototype", "--write", shared / "gains.toml")
    assert result.returncode == 0, result.stderr
    assert victim.read_text() == "precious\n"
    assert (shared / "gains.toml").read_text().startswith("# Written by prctl tune")
    assert not (shared / "gains.toml").is_symlink()


def test_plan_and_plot_out_do_not_follow_planted_links(tmp_path: Path, make_run: MakeRun) -> None:
    victim = _victim(tmp_path)
    plan = tmp_path / "plan"
    (plan / "legacy").mkdir(parents=True)
    (plan / ".table.csv.partial").symlink_to(victim)
    result = prctl("plan", "--rig", "prototype", "--x", "3.5mm", "--y", "3.5mm", "--out", plan)
    assert result.returncode == 0, result.stderr
    figures = tmp_path / "figures"
    figures.mkdir()
    for name in ("index.html", "joints.png"):
        (figures / f".{name}.partial").symlink_to(victim)
    result = prctl("plot", make_run(), "--out", figures)
    assert result.returncode == 0, result.stderr
    assert victim.read_text() == "precious\n"
    assert (plan / "table.csv").is_file() and (figures / "index.html").is_file()


def test_a_target_that_is_a_link_is_refused_before_any_work(tmp_path: Path) -> None:
    victim = _victim(tmp_path)
    link = tmp_path / "gains.toml"
    link.symlink_to(victim)
    result = prctl("tune", "--rig", "prototype", "--write", link)
    assert result.returncode == 2
    assert one_error_line(result) == (
        f"error: {link}: is a symbolic link; prctl writes no file through one: remove it "
        "or give another path"
    )
    assert link.is_symlink() and victim.read_text() == "precious\n"


@pytest.mark.parametrize(
    "write",
    [
        lambda path: write_text_atomic(path, "new\n"),
        lambda path: write_bytes_atomic(path, json_bytes({"new": 1})),
    ],
)
def test_the_one_helper_refuses_a_link_at_the_target(tmp_path: Path, write: object) -> None:
    victim = _victim(tmp_path)
    link = tmp_path / "identify.json"
    link.symlink_to(victim)
    with pytest.raises(ConfigError, match="is a symbolic link"):
        write(link)  # type: ignore[operator]
    assert victim.read_text() == "precious\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["elsewhere", "identify.json"]


def test_a_temporary_file_swapped_while_written_is_not_renamed(tmp_path: Path) -> None:
    victim = _victim(tmp_path)
    target = tmp_path / "out.csv"
    target.write_text("old\n")

    def swap(fh: BinaryIO) -> None:
        fh.write(b"new\n")
        (partial,) = (p for p in tmp_path.iterdir() if p.name.startswith(".out.csv."))
        partial.unlink()  # another user replaces our temporary file by a link
        partial.symlink_to(victim)

    with pytest.raises(FileExistsError, match="was replaced while it was written"):
        write_atomic(target, swap)
    assert target.read_text() == "old\n" and victim.read_text() == "precious\n"


def test_outputs_keep_the_umasks_mode_for_the_group(tmp_path: Path) -> None:
    old = os.umask(0o002)
    try:
        written = write_text_atomic(tmp_path / "shared.txt", "x\n")
    finally:
        os.umask(old)
    assert stat.S_IMODE(written.stat().st_mode) == 0o664  # not mkstemp's 0600


def test_the_run_records_files_are_made_exclusively(tmp_path: Path) -> None:
    victim = _victim(tmp_path)
    (tmp_path / "samples.csv").symlink_to(victim)
    with pytest.raises(FileExistsError):
        SampleWriter(tmp_path / "samples.csv", SampleBuffer(10))
    (tmp_path / ".meta.json.final").symlink_to(victim)  # the name the reservation had
    reserved = ReservedJson(tmp_path / "meta.json", 4096)
    reserved.replace({"status": "completed"})
    assert victim.read_text() == "precious\n"
    assert (tmp_path / "meta.json").read_text().startswith("{")


def test_the_file_is_fsynced_under_its_hidden_name_then_the_directory(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    synced: list[str] = []
    real_fsync = os.fsync

    def fsync(fd: int) -> None:
        synced.append(str(Path(f"/proc/self/fd/{fd}").readlink()))
        real_fsync(fd)

    monkeypatch.setattr(os, "fsync", fsync)
    path = write_text_atomic(tmp_path / "out" / "ch0.txt", "1.000000\n")
    assert path.read_text() == "1.000000\n"
    assert len(synced) == 2
    assert re.fullmatch(r"\.ch0\.txt\.[0-9a-f]{8}\.partial", Path(synced[0]).name)
    assert Path(synced[0]).parent == tmp_path / "out"
    assert synced[1] == str(tmp_path / "out")
    assert [p.name for p in path.parent.iterdir()] == ["ch0.txt"]


def test_a_failed_write_leaves_the_old_file_and_no_partial(tmp_path: Path) -> None:
    path = write_text_atomic(tmp_path / "table.csv", "old\n")

    def half_then_full(fh: BinaryIO) -> None:
        fh.write(b"ne")
        fh.flush()
        raise OSError(errno.ENOSPC, "No space left on device")

    with pytest.raises(OSError, match="No space left"):
        write_atomic(path, half_then_full)
    assert path.read_text() == "old\n"
    assert [p.name for p in tmp_path.iterdir()] == ["table.csv"]
