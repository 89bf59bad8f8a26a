"""Runs as the service's API reports them: JSON-ready dicts built from `meta.json`.

A run's record is its directory; `run_record` is the short form the `runs` request
lists, `outcome` adds what a client needs to end like `prctl run` (exit code, zeroed
outputs, the closing summary). Non-finite numbers become null (the replies are strict
JSON).
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any

from prctl.records.liveness import as_read
from prctl.records.schema import (
    LISTED_KEYS,
    MAX_META_BYTES,
    Meta,
    RunStatus,
    missing_as_none,
    parse_meta,
)
from prctl.records.summary import summary_lines
from prctl.records.writer import json_ready
from prctl.regular_file import UnreadableFileError, read_regular
from prctl.text import printable

log = logging.getLogger("prctl.records")


def run_record(run_dir: Path, meta: Meta) -> dict[str, Any]:
    record: dict[str, Any] = json_ready(
        {
            "dir": str(run_dir),
            "status": meta["status"].value,
            "reason": missing_as_none(lambda: meta["reason"]),
            "mode": missing_as_none(lambda: meta["mode"]),
            "target": missing_as_none(lambda: meta["target"]),
            "error_pu": missing_as_none(lambda: meta["error_pu"]),
            "started": missing_as_none(lambda: meta["times"]["started"]),
        }
    )
    return record


def outcome(run_dir: Path, meta: Meta, exit_code: int) -> dict[str, Any]:
    """A finished run for `status`'s `last`: the record, exit code and closing summary."""
    return run_record(run_dir, meta) | {
        "exit_code": exit_code,
        "outputs_zeroed": bool(missing_as_none(lambda: meta["outputs_zeroed"])),
        "summary": summary_lines(meta),
    }


def read_meta(run_dir: Path) -> Meta | None:
    """A run's `meta.json` as a reader shows it (`interrupted` for a dead `running`), or
    None when it cannot be read (not a run, or half made).

    Only a regular file within the record's cap is opened: a FIFO or a link to a device
    planted in a shared runs directory is skipped (and logged), never waited on or read
    without end.
    """
    path = run_dir / "meta.json"
    try:
        meta = parse_meta(read_regular(path, MAX_META_BYTES).decode(), LISTED_KEYS)
    except UnreadableFileError as exc:
        log.warning("skipping %s: %s", printable(str(path)), exc)
        return None
    except (OSError, ValueError):
        return None
    return as_read(run_dir, meta)


def outcome_from_record(run_dir: Path) -> dict[str, Any] | None:
    """The outcome read back from disk (for a client that lost the service mid-move)."""
    meta = read_meta(run_dir)
    if meta is None or meta["status"] is RunStatus.RUNNING:
        return None
    return outcome(run_dir, meta, meta["status"].exit_code)


def recent_runs(runs_dir: Path, rig: str, limit: int) -> list[dict[str, Any]]:
    """The newest `limit` runs of `rig` under `runs_dir` (directory names sort by time)."""
    try:
        dirs = sorted((p for p in runs_dir.iterdir() if p.is_dir()), reverse=True)
    except OSError:
        return []
    records = []
    for run_dir in dirs:
        meta = read_meta(run_dir)
        if meta is None or meta["rig"] != rig:
            continue
        records.append(run_record(run_dir, meta))
        if len(records) == limit:
            break
    return records
