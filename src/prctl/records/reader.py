"""Reading a run directory back (docs/design.md §8, §9) for figures and comparisons.

A directory that is not a run is refused with one `ConfigError` line naming what is
missing, before anything is plotted.
"""

from __future__ import annotations

import csv
import io
import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from prctl.config import RigConfig, load_rig, validate_rig
from prctl.errors import ConfigError
from prctl.records.liveness import as_read
from prctl.records.schema import MAX_META_BYTES, SAMPLE_COLUMNS, Meta, missing_as_none, parse_meta
from prctl.records.tablefile import parse_table_csv
from prctl.regular_file import UnreadableFileError, read_regular

FloatArray = NDArray[np.float64]

TABLE_COLUMNS = ("t_s", "theta_rad", "xoa_m", "ao0_v", "ao1_v")
#: the largest CSV read: the longest run (a 60 s move, a 60 s settle and 10 000 start
#: samples at 1 ms) writes about 130 000 rows of under 300 bytes, some 40 MB
MAX_CSV_BYTES = 64 * 1024 * 1024


@dataclass(frozen=True)
class RunRecord:
    """One run as it was saved: meta.json, samples.csv and table.csv by column."""

    path: Path
    meta: Meta
    #: numeric samples.csv columns
    samples: dict[str, FloatArray]
    #: samples.csv columns that hold text (e.g. the phase of each tick)
    labels: dict[str, NDArray[np.str_]]
    table: dict[str, FloatArray]


class CutRowWarning(UserWarning):
    """A record's samples.csv ends in a cut row, which reading dropped."""


def _not_a_run(run_dir: Path, what: str) -> ConfigError:
    return ConfigError(f"not a run directory: {what}", source=str(run_dir))


def _read_file(run_dir: Path, name: str, limit: int) -> str:
    """A record's file as text: only a regular file of at most `limit` bytes is opened."""
    path = run_dir / name
    try:
        return read_regular(path, limit).decode()
    except FileNotFoundError:
        raise _not_a_run(run_dir, f"no {name}") from None
    except OSError as exc:
        raise _not_a_run(run_dir, f"{name} is not readable ({exc.strerror})") from None
    except UnreadableFileError as exc:
        raise _not_a_run(run_dir, f"{name} {exc}") from None
    except UnicodeDecodeError:
        raise _not_a_run(run_dir, f"{name} is not UTF-8 text") from None


def _read_meta(run_dir: Path) -> Meta:
    text = _read_file(run_dir, "meta.json", MAX_META_BYTES)
    try:
        return as_read(run_dir, parse_meta(text))
    except ValueError as exc:
        raise _not_a_run(run_dir, str(exc)) from None


def _column(values: list[str]) -> FloatArray | NDArray[np.str_]:
    try:
        return np.array([float(v) for v in values], dtype=np.float64)
    except ValueError:
        return np.array(values, dtype=np.str_)


def _read_samples(run_dir: Path) -> tuple[dict[str, FloatArray], dict[str, NDArray[np.str_]]]:
    path = run_dir / "samples.csv"
    text = _read_file(run_dir, "samples.csv", MAX_CSV_BYTES)
    try:
        rows = list(csv.reader(io.StringIO(text, newline="")))
    except csv.Error as exc:
        raise _not_a_run(run_dir, f"samples.csv is not a CSV table ({exc})") from None
    if len(rows) == 1 and not text.endswith("\n"):
        raise _not_a_run(run_dir, "samples.csv is cut in its header")
    if rows and not text.endswith("\n"):
        # The recording stopped mid-row (a full disk, a killed process): every row
        # before it was written whole.
        rows.pop()
        warnings.warn(
            f"{path}: its last row is cut (the recording stopped mid-write); dropped",
            CutRowWarning,
            stacklevel=2,
        )
    if not rows:
        raise _not_a_run(run_dir, "samples.csv is empty (no header)")
    header = [name.strip() for name in rows[0]]
    missing = [name for name in SAMPLE_COLUMNS if name not in header]
    if missing:
        raise _not_a_run(run_dir, f"samples.csv lacks columns {', '.join(missing)}")
    body = rows[1:]
    short = next((i for i, row in enumerate(body, start=2) if len(row) != len(header)), None)
    if short is not None:
        raise _not_a_run(run_dir, f"samples.csv line {short} does not have {len(header)} fields")
    numbers: dict[str, FloatArray] = {}
    labels: dict[str, NDArray[np.str_]] = {}
    for i, name in enumerate(header):
        column = _column([row[i].strip() for row in body])
        if column.dtype == np.float64:
            numbers[name] = column.astype(np.float64)
        elif name in SAMPLE_COLUMNS:
            raise _not_a_run(run_dir, f"samples.csv column {name} is not numeric")
        else:
            labels[name] = column.astype(np.str_)
    return numbers, labels


def _read_table(run_dir: Path) -> dict[str, FloatArray]:
    text = _read_file(run_dir, "table.csv", MAX_CSV_BYTES)
    try:
        table = parse_table_csv(text)
    except ValueError as exc:
        raise _not_a_run(run_dir, f"table.csv is not readable ({exc})") from None
    missing = [name for name in TABLE_COLUMNS if name not in table]
    if missing:
        raise _not_a_run(run_dir, f"table.csv lacks columns {', '.join(missing)}")
    return table


def load_run(run_dir: Path | str) -> RunRecord:
    """Read a run directory; raises `ConfigError` (one line) when it is not a run."""
    path = Path(run_dir)
    if not path.is_dir():
        raise ConfigError("no such run directory", source=str(path))
    meta = _read_meta(path)
    samples, labels = _read_samples(path)
    return RunRecord(path=path, meta=meta, samples=samples, labels=labels, table=_read_table(path))


def record_rig(record: RunRecord) -> RigConfig:
    """The rig the run used: its config snapshot in meta.json, else the rig by name."""
    snapshot = missing_as_none(lambda: record.meta["config"])
    if isinstance(snapshot, Mapping):
        return validate_rig(snapshot, f"{record.path / 'meta.json'}: config")
    return load_rig(str(record.meta["rig"]))
