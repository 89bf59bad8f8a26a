"""A shared runs directory where someone planted what is not a record's file.

Every reader opens only regular files within the record's caps: a FIFO (which would make
an open wait for ever), a link to `/dev/zero` (which never ends), a directory or a file
too large is refused in one line by `plot`/`compare`, and skipped by the listing the
service's `runs` answers, which must answer at once.
"""

from __future__ import annotations

import os
import threading
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from prctl.records.listing import read_meta, recent_runs
from tests.synthrun import MakeRun
from tests.unit.cli import one_error_line, prctl

#: far longer than any of these takes: without the caps they never end
PATIENCE_S = 60


def _fifo(path: Path) -> None:
    os.mkfifo(path)


def _dev_zero(path: Path) -> None:
    path.symlink_to("/dev/zero")


def _directory(path: Path) -> None:
    path.mkdir()


def _huge(path: Path) -> None:
    with path.open("wb") as fh:
        fh.truncate(100 * 1024 * 1024)  # sparse: no disk taken, over every cap


PLANTED: list[Any] = [
    pytest.param(_fifo, "is a FIFO, not a regular file", id="fifo"),
    pytest.param(_dev_zero, "is a character device, not a regular file", id="zero"),
    pytest.param(_directory, "is a directory, not a regular file", id="directory"),
    pytest.param(_huge, "is larger than", id="huge"),
]


def _plant(run: Path, name: str, make: Callable[[Path], None]) -> None:
    (run / name).unlink()
    make(run / name)


@pytest.mark.parametrize(("make", "said"), PLANTED)
@pytest.mark.parametrize("name", ["meta.json", "samples.csv", "table.csv"])
def test_plot_refuses_a_planted_file_in_one_line(
    make_run: MakeRun, tmp_path: Path, make: Callable[[Path], None], said: str, name: str
) -> None:
    run = make_run()
    _plant(run, name, make)
    result = prctl("plot", run, "--out", tmp_path / "out", timeout=PATIENCE_S)
    assert result.returncode == 2
    line = one_error_line(result)
    assert line.startswith(f"error: {run}: not a run directory: {name} ")
    assert said in line
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(("make", "said"), PLANTED)
def test_the_listing_skips_a_planted_meta_and_answers_at_once(
    make_run: MakeRun, make: Callable[[Path], None], said: str, caplog: pytest.LogCaptureFixture
) -> None:
    good, planted = make_run(), make_run()
    _plant(planted, "meta.json", make)
    listed: list[list[dict[str, Any]]] = []
    # a thread, so that a listing that hangs fails the test instead of stopping the suite
    lister = threading.Thread(
        target=lambda: listed.append(recent_runs(good.parent, "prototype", 10)), daemon=True
    )
    lister.start()
    lister.join(PATIENCE_S)
    assert listed, "the listing did not answer"
    assert [Path(r["dir"]) for r in listed[0]] == [good]
    assert read_meta(planted) is None
    assert f"skipping {planted / 'meta.json'}: {said}" in caplog.text
