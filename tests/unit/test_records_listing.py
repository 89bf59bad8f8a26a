"""Runs as the API reports them: short records and outcomes read from meta.json."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from prctl.records.listing import (
    outcome_from_record,
    recent_runs,
)
from prctl.records.liveness import RunDirLock


def write_run(runs: Path, name: str, rig: str, status: str = "completed") -> Path:
    run_dir = runs / name
    run_dir.mkdir(parents=True)
    meta: dict[str, Any] = {
        "status": status,
        "reason": "",
        "mode": "feedforward",
        "rig": rig,
        "target": {"x_m": 0.0035, "y_m": 0.0035},
        "error_pu": {"x": 0.01, "y": None},
        "times": {"started": f"{name} started"},
        "final": None,
        "timing": {"period_s": 0.01, "ticks": 10, "table_ticks": 8, "settle_ticks": 2},
        "clipped_samples": {"total": 0},
        "outputs_zeroed": True,
    }
    (run_dir / "meta.json").write_text(json.dumps(meta))
    return run_dir


def test_recent_runs_are_this_rigs_newest_first(tmp_path: Path) -> None:
    for name, rig in [
        ("20260101-100000-fast", "fast"),
        ("20260101-110000-other", "other"),
        ("20260101-120000-fast", "fast"),
        ("20260101-120000-fast-2", "fast"),
    ]:
        write_run(tmp_path, name, rig)
    (tmp_path / "20260101-130000-fast").mkdir()  # no meta.json: not a run (yet)
    (tmp_path / "notes.txt").write_text("not a run")
    runs = recent_runs(tmp_path, "fast", 2)
    assert [Path(r["dir"]).name for r in runs] == ["20260101-120000-fast-2", "20260101-120000-fast"]
    assert runs[0] == {
        "dir": str(tmp_path / "20260101-120000-fast-2"),
        "status": "completed",
        "reason": "",
        "mode": "feedforward",
        "target": {"x_m": 0.0035, "y_m": 0.0035},
        "error_pu": {"x": 0.01, "y": None},
        "started": "20260101-120000-fast-2 started",
    }
    assert len(recent_runs(tmp_path, "fast", 10)) == 3
    assert recent_runs(tmp_path / "missing", "fast", 10) == []


def test_an_outcome_read_back_from_the_record(tmp_path: Path) -> None:
    done = outcome_from_record(write_run(tmp_path, "a", "fast", "aborted"))
    assert done is not None
    assert (done["status"], done["exit_code"], done["outputs_zeroed"]) == ("aborted", 1, True)
    assert done["summary"][0] == "aborted" and done["summary"][-1] == "outputs zeroed: yes"
    running = write_run(tmp_path, "b", "fast", "running")
    lock = RunDirLock(running)  # as the move's process holds it
    try:
        assert outcome_from_record(running) is None
    finally:
        lock.release()
    assert outcome_from_record(tmp_path / "none") is None
