"""Files written whole or not at all, and fsynced: the file before its rename, the
directory after it (prctl.atomic, used for meta.json, table.csv, legacy/ and figures)."""

from __future__ import annotations

import errno
import os
from pathlib import Path

import pytest

from prctl.atomic import write_atomic, write_text_atomic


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
    assert synced == [str(tmp_path / "out" / ".ch0.txt.partial"), str(tmp_path / "out")]
    assert [p.name for p in path.parent.iterdir()] == ["ch0.txt"]


def test_a_failed_write_leaves_the_old_file_and_no_partial(tmp_path: Path) -> None:
    path = write_text_atomic(tmp_path / "table.csv", "old\n")

    def half_then_full(partial: Path) -> None:
        partial.write_text("ne")
        raise OSError(errno.ENOSPC, "No space left on device")

    with pytest.raises(OSError, match="No space left"):
        write_atomic(path, half_then_full)
    assert path.read_text() == "old\n"
    assert [p.name for p in tmp_path.iterdir()] == ["table.csv"]
