"""A disk that fills during a move: the move runs to its end, recording stopped, and
ends `failed` with its outputs zeroed, its summary printed and a final meta.json (its
space reserved at the start); the record reads back (a cut last row dropped)."""

from __future__ import annotations

import time
import warnings
from pathlib import Path

import pytest

from prctl.records.listing import recent_runs
from prctl.records.reader import load_run
from tests.service.live import MOVE_TIME, THESIS, Service
from tests.sim.runs import LiveRun, meta, run_cli
from tests.tmpfs import fill, tmpfs
from tests.unit.cli import one_error_line

#: wall-time moves on a full tmpfs
pytestmark = pytest.mark.slow

#: room for a record's start (table.csv, legacy/, meta.json and its reservation)
DISK = "2m"


def test_a_disk_filled_mid_move_ends_the_record_failed_and_final(
    tmp_path: Path, patient_rig: str
) -> None:
    with tmpfs(tmp_path / "disk", DISK) as disk:
        # SCHED_FIFO where permitted, and a patient rig: a loaded machine must not abort
        # the move first
        run = LiveRun(disk / "runs", "--move-time", "2", "--rt-priority", "10", rig=patient_rig)
        run_dir = run.wait_for_loop()
        time.sleep(1.0)  # a batch of rows or two on disk, then no room for more
        fill(disk)
        code, out, err = run.finish()
        assert code == 1, err
        assert "Traceback" not in err
        m = meta(run_dir)
        assert m["status"] == "failed"
        assert m["reason"].startswith(
            "recording stopped: writing samples.csv failed (No space left on device)"
        )
        assert m["reason"].endswith("; the move ran to its end")
        assert m["outputs_zeroed"] is True
        timing = m["timing"]
        # every planned tick ran or, a period late, was skipped (counted)
        planned = timing["table_ticks"] + timing["settle_ticks"]
        assert timing["ticks"] + timing["skipped_periods"] == planned
        assert m["final"] is not None  # from the rows kept in memory
        assert f"failed: {m['reason']}" in out
        assert "outputs zeroed: yes" in out
        assert not list(run_dir.glob(".meta.json.*.partial"))  # the reservation used up
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # the last row may be cut mid-write
            record = load_run(run_dir)
        assert 0 < record.samples["t_s"].size < m["timing"]["ticks"]
        assert recent_runs(disk / "runs", "prototype", 1)[0]["status"] == "failed"


def test_a_full_disk_before_the_move_is_refused_before_anything_moves(tmp_path: Path) -> None:
    with tmpfs(tmp_path / "disk", DISK) as disk:
        (disk / "runs").mkdir()
        fill(disk)
        result, run_dir = run_cli(disk / "runs", "--virtual-time")
        assert result.returncode == 1, result.stderr
        assert run_dir is None
        said = one_error_line(result)
        assert "cannot start the run record under" in said
        assert said.endswith("(No space left on device); nothing moved")
        assert "outputs zeroed" not in result.stdout  # no loop, so no summary


def test_the_service_refuses_a_move_it_cannot_record_as_failed(tmp_path: Path) -> None:
    with tmpfs(tmp_path / "runs", DISK) as runs:
        fill(runs)
        service = Service(tmp_path)
        try:
            service.wait_ready()
            reply = service.call("move", **({"move_time": MOVE_TIME} | THESIS))
            assert reply["ok"] is False and reply["error"] == "failed"
            assert reply["message"].startswith(f"cannot start the run record under {runs}")
            assert service.call("status")["state"] == "idle"
        finally:
            assert service.stop() == 0, service.output()
        assert "Traceback" not in service.output()[1]


def test_a_disk_too_small_for_the_records_start_leaves_no_run_directory(tmp_path: Path) -> None:
    # room for the run directory and some of its start, not for meta.json's reservation
    with tmpfs(tmp_path / "disk", "180k") as disk:
        for _ in range(2):
            result, run_dir = run_cli(disk, "--virtual-time")
            assert result.returncode == 1, result.stderr
            assert one_error_line(result).endswith("(No space left on device); nothing moved")
            assert run_dir is None
            assert list(disk.iterdir()) == []
