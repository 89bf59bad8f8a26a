"""The run record's life (records.recording.Recording) on every way a run can end.

The object itself: a record that finishes, one the disk cannot start (nothing is left),
one whose disk fills mid-run (rows lost, the end kept), one an exception leaves (made
final `failed`), one whose process is killed (`interrupted`). Then a run on the fake
board through each of the runner's exits, completed, aborted, board fault, signal and
disk full: each leaves a final record, its lock released and its reservation used.
"""

from __future__ import annotations

import errno
import json
import os
import signal
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from prctl.clock import VirtualClock
from prctl.config import RigConfig
from prctl.errors import EXIT_ABORTED, EXIT_INTERRUPTED, BoardError, RecordError
from prctl.plan.moveplan import home_pose, plan_table
from prctl.records import recording
from prctl.records.listing import recent_runs
from prctl.records.liveness import as_read, is_held
from prctl.records.meta import initial_meta
from prctl.records.recording import Recording
from prctl.records.schema import MOVE, Column, Meta, RunStatus, meta_from_json
from prctl.runner import AbortRequest, Progress, RunResult, abort_on_signals
from tests.tmpfs import fill, tmpfs
from tests.unit.fakeboard import FakeBoard, Faults, Joints
from tests.unit.fakemove import THESIS, move, planned_joints, read_meta, samples

ROOT = Path(__file__).parents[2]
ROWS = 50


def open_record(rig: RigConfig, runs_dir: Path) -> Recording:
    """A move's record as the runner opens it, the thesis's table, room for its ticks."""
    table = plan_table(rig, home_pose(rig), THESIS.x_m, THESIS.y_m)
    clock = VirtualClock()
    board = FakeBoard(rig, clock, lambda _t: (0.0, 0.0))
    meta = initial_meta(
        rig=rig,
        board=board,
        board_url="fake://",
        clock=clock,
        target={"x_m": THESIS.x_m, "y_m": THESIS.y_m},
        start={
            "theta_rad": 0.0,
            "xoa_m": 0.085,
            "theta_pot_v": 0.0,
            "xoa_pot_v": 0.0,
            "samples": 1,
        },
        table=table,
        mode="feedforward",
        settle_ticks=100,
        kind="move",
        identify=None,
    )
    return Recording.open(runs_dir, rig.name, table, meta, table.trajectory.ticks + 100)


def add_rows(record: Recording, n: int) -> None:
    """`n` move-phase rows that wrote their outputs, as the loop publishes them."""
    for _ in range(n):
        k = record.samples.count
        row = record.samples.next_row()
        row[:] = 0.25
        row[Column.t_s], row[Column.k], row[Column.phase] = k * 0.01, k, MOVE
        record.samples.publish()


def ended(record: Recording, status: RunStatus) -> Meta:
    """The running meta, ended as the runner ends it (`status`, a reason, an end time)."""
    done = record.meta.copy()
    done["status"], done["reason"] = status, "as the test ended it"
    done["times"] = done["times"] | {"ended": "2026-01-01T00:00:00.000+00:00"}
    return done


def on_disk(run_dir: Path) -> dict[str, Any]:
    meta: dict[str, Any] = json.loads((run_dir / "meta.json").read_text())
    return meta


def reservations(run_dir: Path) -> list[Path]:
    """The final meta.json's reserved space: a hidden file of a name made afresh."""
    return sorted(run_dir.glob(".meta.json.*.partial"))


def assert_final(run_dir: Path) -> dict[str, Any]:
    """The record is over: lock free, reservation used, meta.json not `running`."""
    assert not is_held(run_dir)
    assert reservations(run_dir) == []
    meta = on_disk(run_dir)
    assert meta["status"] != "running" and meta["times"]["ended"] is not None
    return meta


def open_fds() -> int:
    return len(list(Path("/proc/self/fd").iterdir()))


def test_a_record_is_running_and_locked_until_finished_then_final_and_whole(
    rig: RigConfig, tmp_path: Path
) -> None:
    with open_record(rig, tmp_path) as record:
        run_dir = record.run_dir
        assert run_dir.parent == tmp_path and is_held(run_dir)
        assert on_disk(run_dir)["status"] == "running"
        assert as_read(run_dir, record.meta)["status"] is RunStatus.RUNNING
        assert len(reservations(run_dir)) == 1 and reservations(run_dir)[0].is_file()
        assert (run_dir / "table.csv").is_file()
        add_rows(record, ROWS)
        assert record.end_rows() == []
        done = record.finish(ended(record, RunStatus.COMPLETED))
    meta = assert_final(run_dir)
    assert meta == done | {"status": "completed"}
    assert list(meta) == list(record.meta)  # the running meta's keys, in its order
    lines = (run_dir / "samples.csv").read_text().splitlines()
    assert len(lines) == 1 + ROWS and lines[1].split(",")[Column.phase] == "move"
    assert len((run_dir / "legacy" / "ch0.txt").read_text().splitlines()) == ROWS


@pytest.mark.parametrize(
    "step", ["save_table", "write_bytes_atomic", "ReservedJson", "SampleWriter"]
)
def test_a_record_the_disk_cannot_start_leaves_nothing_behind(
    rig: RigConfig, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, step: str
) -> None:
    def disk_full(*_args: object) -> None:
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(recording, step, disk_full)
    before = open_fds()
    with pytest.raises(RecordError) as refused:
        open_record(rig, tmp_path)
    assert str(refused.value) == (
        f"cannot start the run record under {tmp_path} (No space left on device); nothing moved"
    )
    assert list(tmp_path.iterdir()) == []
    assert open_fds() == before  # the lock's and the reservation's descriptors closed


def test_a_full_disk_before_the_start_is_refused_on_a_real_file_system(
    rig: RigConfig, tmp_path: Path
) -> None:
    with tmpfs(tmp_path / "disk", "1m") as disk:
        (disk / "runs").mkdir()
        fill(disk)
        with pytest.raises(RecordError, match=r"\(No space left on device\); nothing moved$"):
            open_record(rig, disk / "runs")
        assert list((disk / "runs").iterdir()) == []


def test_a_disk_that_fills_mid_run_costs_rows_not_the_records_end(
    rig: RigConfig, tmp_path: Path
) -> None:
    with tmpfs(tmp_path / "disk", "2m") as disk, open_record(rig, disk) as record:
        add_rows(record, ROWS)
        fill(disk)
        add_rows(record, ROWS)
        lost = record.end_rows()
        done = record.finish(ended(record, RunStatus.FAILED))
        assert lost[0].startswith(
            "recording stopped: writing samples.csv failed (No space left on device); it holds "
        )
        assert lost[1:] == ["writing legacy/ failed (No space left on device)"]
        meta = assert_final(record.run_dir)
        assert meta == done | {"status": "failed"}


@pytest.mark.parametrize(
    ("raised", "reason"),
    [
        (BoardError("the board went away"), "BoardError: the board went away"),
        (KeyboardInterrupt(), "KeyboardInterrupt"),
    ],
)
def test_a_record_an_exception_leaves_is_made_final_as_failed(
    rig: RigConfig, tmp_path: Path, raised: BaseException, reason: str
) -> None:
    with pytest.raises(type(raised)), open_record(rig, tmp_path) as record:
        add_rows(record, ROWS)
        raise raised
    meta = assert_final(record.run_dir)
    assert meta["status"] == "failed" and meta["outputs_zeroed"] is False
    assert meta["reason"] == f"the run left before its outcome was recorded ({reason})"
    assert len((record.run_dir / "samples.csv").read_text().splitlines()) == 1 + ROWS


KEEP_OPEN = """
import sys, time
from pathlib import Path
from prctl.config import load_rig
from tests.unit.test_records_recording import ROWS, add_rows, open_record
record = open_record(load_rig("prototype"), Path(sys.argv[1]))
add_rows(record, ROWS)
samples = record.run_dir / "samples.csv"
while len(samples.read_text().splitlines()) < 1 + ROWS:  # the writer's next batch
    time.sleep(0.01)
print(record.run_dir, flush=True)
time.sleep(60)
"""


def test_a_process_killed_with_the_record_open_leaves_it_interrupted(tmp_path: Path) -> None:
    child = subprocess.Popen(
        [sys.executable, "-c", KEEP_OPEN, str(tmp_path)],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert child.stdout is not None
        run_dir = Path(child.stdout.readline().strip())
        meta = meta_from_json(on_disk(run_dir))
        assert is_held(run_dir) and as_read(run_dir, meta)["status"] is RunStatus.RUNNING
    finally:
        child.send_signal(signal.SIGKILL)
        child.wait(30)
    assert as_read(run_dir, meta)["status"] is RunStatus.INTERRUPTED
    assert recent_runs(tmp_path, "prototype", 1)[0]["status"] == "interrupted"
    assert len((run_dir / "samples.csv").read_text().splitlines()) == 1 + ROWS


# The runner's ways out, each through the record.


def at_tick(k: int, act: Any) -> Any:
    def progress(p: Progress) -> None:
        if p.tick == k and p.stage == "move":
            act()

    return progress


def runaway(rig: RigConfig, _clock: VirtualClock) -> Joints:
    plan = planned_joints(rig, THESIS, rig.control.period)
    return lambda t: (plan(t)[0] + max(0.0, t - 1.0) * 2.0, plan(t)[1])


def assert_recorded(result: RunResult, rows: int | None = None) -> dict[str, Any]:
    meta = assert_final(result.run_dir)
    assert meta == read_meta(result.run_dir) == dict(result.meta)
    assert (meta["status"], meta["reason"]) == (result.status, result.reason)
    assert meta["outputs_zeroed"] is True
    if rows is not None:
        assert meta["timing"]["ticks"] == rows == len(samples(result.run_dir)["t_s"])
    return meta


def test_a_completed_run_ends_its_record(rig: RigConfig, tmp_path: Path) -> None:
    result, _ = move(rig, tmp_path)
    assert (result.status, result.exit_code) == ("completed", 0)
    assert_recorded(result, 461)


def test_an_aborted_run_ends_its_record(rig: RigConfig, tmp_path: Path) -> None:
    result, _ = move(rig, tmp_path, runaway)
    assert (result.status, result.exit_code) == ("aborted", EXIT_ABORTED)
    assert "outside its travel" in result.reason
    assert_recorded(result, int(result.meta["timing"]["ticks"]))


def test_a_board_fault_ends_its_record(rig: RigConfig, tmp_path: Path) -> None:
    faults = Faults(write_error_at=120)
    result, _ = move(rig, tmp_path, faults=faults)
    assert (result.status, result.exit_code) == ("failed", EXIT_ABORTED)
    assert result.reason == "board error: injected D/A failure"
    assert_recorded(result, 121)


@pytest.mark.parametrize(
    ("signum", "code"), [(signal.SIGINT, EXIT_INTERRUPTED), (signal.SIGTERM, EXIT_ABORTED)]
)
def test_a_signal_ends_its_record_with_the_signals_exit_code(
    rig: RigConfig, tmp_path: Path, signum: signal.Signals, code: int
) -> None:
    abort = AbortRequest()
    with abort_on_signals(abort):
        result, _ = move(
            rig, tmp_path, abort=abort, progress=at_tick(150, lambda: os.kill(os.getpid(), signum))
        )
    assert (result.status, result.reason) == ("aborted", f"{signum.name} received")
    assert result.exit_code == code
    assert_recorded(result, 151)


def test_a_disk_full_mid_run_ends_its_record_failed(rig: RigConfig, tmp_path: Path) -> None:
    with tmpfs(tmp_path / "disk", "2m") as disk:
        result, _ = move(rig, disk, progress=at_tick(100, lambda: fill(disk)))
        assert (result.status, result.exit_code) == ("failed", EXIT_ABORTED)
        assert result.reason.startswith(
            "recording stopped: writing samples.csv failed (No space left on device)"
        )
        assert result.reason.endswith("; the move ran to its end")
        meta = assert_recorded(result)
        assert meta["timing"]["ticks"] == 461 and meta["final"] is not None
        assert meta["problems"][0] == result.reason.removesuffix("; the move ran to its end")
        kept = (result.run_dir / "samples.csv").read_text().splitlines()[1:]
        assert len(kept) < 461
