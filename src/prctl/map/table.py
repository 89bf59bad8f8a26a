"""The map's table: `map.csv` (one row per set point and mode) and `map.json` (the same
rows, the request and the summary), each written whole then renamed."""

from __future__ import annotations

import csv
import io
import json
import math
from pathlib import Path

from prctl.atomic import write_text_atomic
from prctl.map.report import COLUMNS, Row


def _cell(value: object) -> object:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return ""
    return value


def write_csv(path: Path, rows: list[Row]) -> Path:
    text = io.StringIO()
    writer = csv.writer(text, lineterminator="\n")
    writer.writerow(COLUMNS)
    for row in rows:
        writer.writerow([_cell(row[c]) for c in COLUMNS])
    return write_text_atomic(path, text.getvalue())


def _json_value(value: object) -> object:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def write_json(path: Path, header: dict[str, object], rows: list[Row]) -> Path:
    document = {
        **header,
        "points": [{c: _json_value(row[c]) for c in COLUMNS} for row in rows],
    }
    return write_text_atomic(path, json.dumps(document, indent=1, allow_nan=False) + "\n")
