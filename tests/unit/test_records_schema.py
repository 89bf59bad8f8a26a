"""The run record's shape: statuses and their exit codes, meta.json in and out unchanged."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from prctl.errors import EXIT_ABORTED, EXIT_OK
from prctl.records.schema import (
    COLUMNS,
    SAMPLE_COLUMNS,
    Column,
    RunStatus,
    meta_from_json,
    meta_to_json,
    missing_as_none,
    parse_meta,
)
from tests.synthrun import MakeRun


@pytest.mark.parametrize(
    ("status", "code"),
    [
        (RunStatus.COMPLETED, EXIT_OK),
        (RunStatus.ABORTED, EXIT_ABORTED),
        (RunStatus.FAILED, EXIT_ABORTED),
        (RunStatus.RUNNING, EXIT_ABORTED),
    ],
)
def test_each_status_implies_its_exit_code(status: RunStatus, code: int) -> None:
    assert status.exit_code == code


def documented_columns() -> list[str]:
    """samples.csv's header as docs/design.md §8 lists it (the indented lines after its name)."""
    design = (Path(__file__).parents[2] / "docs" / "design.md").read_text(encoding="utf-8")
    after = design.split("`samples.csv`, one row per tick", 1)[1].split("\n\n", 2)[1]
    return [name.strip() for name in after.replace("\n", " ").split(",")]


def test_the_sample_columns_are_the_documented_header_and_index_a_row() -> None:
    assert list(COLUMNS) == documented_columns()
    assert SAMPLE_COLUMNS == COLUMNS[:10] and SAMPLE_COLUMNS[-1] == "xoa_m"
    assert Column._asdict() == {name: index for index, name in enumerate(documented_columns())}
    assert (Column.t_s, Column.k, Column.write_s) == (0, 10, 18)


def test_meta_reads_and_writes_back_as_it_was_on_disk(make_run: MakeRun) -> None:
    doc = json.loads((make_run() / "meta.json").read_text())
    meta = meta_from_json(doc)
    assert meta["status"] is RunStatus(doc["status"])
    back = meta_to_json(meta)
    assert json.loads(json.dumps(back, allow_nan=False)) == doc
    assert type(back["status"]) is str


def test_a_lister_asks_only_what_it_names() -> None:
    half_made = {"status": "running", "rig": "prototype"}
    assert meta_from_json(half_made, ("status", "rig"))["status"] is RunStatus.RUNNING
    with pytest.raises(ValueError, match=r"meta\.json lacks target\.x_m"):
        meta_from_json(half_made)
    with pytest.raises(ValueError, match="not a JSON object"):
        meta_from_json([half_made])


def test_missing_as_none_is_none_only_where_the_key_is_absent() -> None:
    meta = meta_from_json({"status": "failed", "rig": "prototype", "final": None}, ())
    assert missing_as_none(lambda: meta["rt"]) is None
    assert missing_as_none(lambda: meta["status"]) is RunStatus.FAILED
    with pytest.raises(TypeError):
        missing_as_none(lambda: meta["final"]["samples"])  # type: ignore[index]


def test_a_key_given_twice_at_any_depth_is_not_a_record(make_run: MakeRun) -> None:
    text = (make_run() / "meta.json").read_text()
    assert parse_meta(text)["status"] is RunStatus.COMPLETED
    nested = text.replace('"target": {', '"target": {"x_m": 1.0, ', 1)
    assert nested != text
    with pytest.raises(ValueError, match=re.escape('ambiguous (the key "x_m" is given twice)')):
        parse_meta(nested)
