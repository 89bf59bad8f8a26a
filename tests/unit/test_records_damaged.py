"""Records damaged by a full disk, a killed process or a hostile hand: read or refused.

A samples.csv cut mid-row loses that row only (said once, as a warning); a meta.json
nested 100 000 deep, or not a record at all, is one `error:` line and exit 2, also in
the service's listing (skipped, never a traceback); a record left `running` by a dead
process reads as `interrupted`.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import pytest

from prctl.errors import ConfigError
from prctl.records.listing import outcome_from_record, read_meta, recent_runs
from prctl.records.liveness import RunDirLock
from prctl.records.reader import CutRowWarning, load_run
from prctl.records.schema import MAX_META_NESTING, RunStatus
from tests.synthrun import MakeRun
from tests.unit.cli import one_error_line, prctl


def cut_last_row(run: Path) -> int:
    """Cut samples.csv in the middle of its last row; the number of whole rows left."""
    path = run / "samples.csv"
    text = path.read_text()
    last = text.rstrip("\n").rfind("\n")
    path.write_text(text[: last + 1 + (len(text) - last) // 2])
    return text.count("\n") - 2


def test_a_cut_last_row_is_dropped_with_a_warning(make_run: MakeRun) -> None:
    run = make_run()
    whole = cut_last_row(run)
    with pytest.warns(CutRowWarning, match="its last row is cut"):
        record = load_run(run)
    assert record.samples["t_s"].size == whole


def test_a_cut_row_elsewhere_is_still_refused(make_run: MakeRun) -> None:
    run = make_run()
    lines = (run / "samples.csv").read_text().splitlines(keepends=True)
    lines[5] = lines[5][:20] + "\n"
    (run / "samples.csv").write_text("".join(lines))
    with pytest.raises(ConfigError, match="line 6 does not have"):
        load_run(run)


@pytest.mark.parametrize("command", ["plot", "compare"])
def test_plot_and_compare_read_a_record_with_a_cut_row(
    make_run: MakeRun, tmp_path: Path, command: str
) -> None:
    run = make_run()
    cut_last_row(run)
    result = prctl(command, run, "--out", tmp_path / "out")
    assert result.returncode == 0, result.stderr
    assert result.stderr.startswith("warning: ")
    assert "its last row is cut" in result.stderr
    assert "Traceback" not in result.stderr


def _header_cut(text: str) -> str:
    return text[: text.index(",")]


def _huge_field(text: str) -> str:
    header, first, rest = text.split("\n", 2)
    return f"{header}\n{'1' * 200_000}{first}\n{rest}"


@pytest.mark.parametrize(
    ("damage", "said"),
    [
        (_header_cut, "samples.csv is cut in its header"),
        (_huge_field, "samples.csv is not a CSV table (field larger than field limit"),
    ],
)
@pytest.mark.parametrize("command", ["plot", "compare"])
def test_a_samples_csv_no_reader_can_use_is_one_line_and_exit_2(
    make_run: MakeRun,
    tmp_path: Path,
    command: str,
    damage: Callable[[str], str],
    said: str,
) -> None:
    run = make_run()
    path = run / "samples.csv"
    path.write_text(damage(path.read_text()))
    result = prctl(command, run, "--out", tmp_path / "out")
    assert result.returncode == 2
    assert said in one_error_line(result)  # no warning beside it
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("command", ["plot", "compare"])
def test_huge_values_in_samples_are_drawn_without_numpy_warnings(
    make_run: MakeRun, tmp_path: Path, command: str
) -> None:
    run = make_run()
    path = run / "samples.csv"
    header, *rows = path.read_text().splitlines()
    names = header.split(",")
    for i in (3, 4):
        cells = rows[i].split(",")
        for name in ("lateness_s", "ai0_v", "ao0_v", "theta_rad"):
            cells[names.index(name)] = "1e308"
        rows[i] = ",".join(cells)
    path.write_text("\n".join([header, *rows]) + "\n")
    result = prctl(command, run, "--out", tmp_path / "out")
    assert result.returncode == 0, result.stderr
    assert result.stderr == ""


def deep(depth: int) -> str:
    return '{"status": "completed", "rig": "prototype", "x": ' + "[" * depth + "]" * depth + "}"


@pytest.mark.parametrize(
    ("text", "said"),
    [
        (deep(100_000), f"nests deeper than {MAX_META_NESTING} levels"),
        (deep(MAX_META_NESTING), f"nests deeper than {MAX_META_NESTING} levels"),
        ("[1, 2]", "is not a JSON object"),
        ('{"status": ', "is not readable JSON"),
        ('{"status": "completed", "rig": "prototype"}', "meta.json lacks target.x_m"),
        (
            '{"status": "running", "rig": "prototype", "status": "completed"}',
            'meta.json is ambiguous (the key "status" is given twice)',
        ),
    ],
)
@pytest.mark.parametrize("command", ["plot", "compare"])
def test_a_malformed_meta_is_one_line_and_exit_2(
    make_run: MakeRun, tmp_path: Path, command: str, text: str, said: str
) -> None:
    run = make_run()
    (run / "meta.json").write_text(text)
    result = prctl(command, run, "--out", tmp_path / "out")
    assert result.returncode == 2
    assert said in one_error_line(result)
    assert not (tmp_path / "out").exists()


def test_the_listing_skips_a_malformed_meta(make_run: MakeRun) -> None:
    good, bad = make_run(), make_run()
    (bad / "meta.json").write_text(deep(100_000))
    assert read_meta(bad) is None
    listed = recent_runs(good.parent, "prototype", 10)
    assert [Path(r["dir"]) for r in listed] == [good]


def set_running(run: Path) -> None:
    meta = json.loads((run / "meta.json").read_text())
    (run / "meta.json").write_text(json.dumps(meta | {"status": "running"}))


def test_a_running_record_reads_running_while_its_lock_is_held(make_run: MakeRun) -> None:
    run = make_run()
    set_running(run)
    lock = RunDirLock(run)
    try:
        assert load_run(run).meta["status"] is RunStatus.RUNNING
        assert recent_runs(run.parent, "prototype", 1)[0]["status"] == "running"
        assert outcome_from_record(run) is None  # not ended: a follower waits on
    finally:
        lock.release()
    # the holder gone, the same record is a move that never ended
    record = load_run(run)
    assert record.meta["status"] is RunStatus.INTERRUPTED
    assert "ended before the move did" in record.meta["reason"]
    assert recent_runs(run.parent, "prototype", 1)[0]["status"] == "interrupted"
