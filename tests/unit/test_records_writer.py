"""The run directory: unique names, whole meta.json, samples appended by a thread."""

from __future__ import annotations

import errno
import json
import math
import time
from datetime import datetime
from pathlib import Path

import numpy as np
import pytest

from prctl.atomic import write_bytes_atomic
from prctl.records.buffer import SampleBuffer
from prctl.records.schema import COLUMNS, Column
from prctl.records.writer import SampleWriter, create_run_dir, json_bytes

WHEN = datetime(2026, 3, 4, 5, 6, 7)


def test_run_dirs_are_named_by_time_and_rig_and_never_reused(tmp_path: Path) -> None:
    runs = tmp_path / "runs"
    first = create_run_dir(runs, "prototype", WHEN)
    second = create_run_dir(runs, "prototype", WHEN)
    odd = create_run_dir(runs, "my rig/../x", WHEN)
    assert first.name == "20260304-050607-prototype"
    assert second.name == "20260304-050607-prototype-2"
    assert odd.parent == runs and "/" not in odd.name and odd.is_dir()


def test_meta_json_is_replaced_whole_with_nan_as_null(tmp_path: Path) -> None:
    path = tmp_path / "meta.json"
    write_bytes_atomic(path, json_bytes({"status": "running", "x": 1.5}))
    write_bytes_atomic(path, json_bytes({"status": "done", "bad": math.nan, "pair": (1, 2)}))
    assert json.loads(path.read_text()) == {"status": "done", "bad": None, "pair": [1, 2]}
    assert [p.name for p in tmp_path.iterdir()] == ["meta.json"]


def fill(buffer: SampleBuffer, n: int) -> None:
    for i in range(n):
        row = buffer.next_row()
        row[:] = i + 0.5
        row[Column.k] = i
        row[Column.phase] = i % 2
        if i == 2:
            row[Column.ao0_v] = math.nan
        buffer.publish()


def test_the_writer_appends_published_rows_while_running(tmp_path: Path) -> None:
    buffer = SampleBuffer(100)
    path = tmp_path / "samples.csv"
    writer = SampleWriter(path, buffer, interval=0.05).start()
    assert path.read_text() == ",".join(COLUMNS) + "\n"
    fill(buffer, 5)
    deadline = time.monotonic() + 5
    while writer.written < 5 and time.monotonic() < deadline:
        time.sleep(0.01)
    lines = path.read_text().splitlines()
    assert len(lines) == 6
    cells = lines[3].split(",")
    assert cells[Column.k] == "2" and cells[Column.phase] == "move"
    assert cells[Column.ao0_v] == "nan" and float(cells[Column.t_s]) == 2.5
    assert lines[2].split(",")[Column.phase] == "settle"
    fill(buffer, 3)  # rows 5..7
    writer.close()
    data = np.genfromtxt(path, delimiter=",", names=True, dtype=None, encoding="utf-8")
    assert list(data["k"]) == [0, 1, 2, 3, 4, 0, 1, 2]
    assert writer.error is None


def test_a_disk_error_is_kept_not_raised(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    buffer = SampleBuffer(10)
    writer = SampleWriter(tmp_path / "samples.csv", buffer)
    fill(buffer, 2)

    def disk_full(_text: str) -> None:
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(writer, "_append", disk_full)
    writer.drain()
    writer.close()
    assert writer.error == (
        "recording stopped: writing samples.csv failed (No space left on device); "
        "it holds 0 of the move's rows"
    )
    assert writer.written == 0


@pytest.mark.parametrize("count", [0, 3])
def test_close_writes_the_rest(tmp_path: Path, count: int) -> None:
    buffer = SampleBuffer(10)
    writer = SampleWriter(tmp_path / "samples.csv", buffer, interval=60).start()
    fill(buffer, count)
    writer.close()
    assert len((tmp_path / "samples.csv").read_text().splitlines()) == 1 + count
