"""A whole move on the fake board in virtual time: outcome, record, and every way out."""

from __future__ import annotations

import json
import math
import re
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from prctl.clock import VirtualClock
from prctl.config import RigConfig, load_rig
from prctl.errors import EXIT_INTERRUPTED, MoveCancelledError, UnreachableError
from prctl.plan.moveplan import home_pose, plan_table
from prctl.records.buffer import COLUMNS
from prctl.records.legacy import AD_FILES, TABLE_FILES
from prctl.runner import AbortRequest, MoveOptions, PlannedMove, Progress, Target, run_move
from prctl.runner.move import RunResult
from tests.unit.fakeboard import FakeBoard, Faults, Joints

IN = 0.0254
THESIS = Target(0.1378 * IN, 0.1378 * IN)  # TRQJOHN.C's set point, 35/254 in
SPEC_COLUMNS = COLUMNS[:10]


@pytest.fixture(scope="module")
def rig() -> RigConfig:
    return load_rig("prototype")


def planned_joints(rig: RigConfig, target: Target, t0: float) -> Joints:
    """Joints that follow the plan exactly, tick k of the move at clock time t0 + k·period."""
    tr = plan_table(rig, home_pose(rig), target.x_m, target.y_m).trajectory

    def joints(t: float) -> tuple[float, float]:
        return (
            float(np.interp(t - t0, tr.t, tr.theta)),
            float(np.interp(t - t0, tr.t, tr.xoa)),
        )

    return joints


def at_home(rig: RigConfig) -> Joints:
    home = home_pose(rig)
    return lambda _t: (home.theta, home.xoa)


def move(
    rig: RigConfig,
    tmp_path: Path,
    joints: Callable[[RigConfig, VirtualClock], Joints] | None = None,
    *,
    faults: Faults | None = None,
    target: Target = THESIS,
    abort: AbortRequest | None = None,
    progress: Callable[[Progress], None] | None = None,
    **options: Any,
) -> tuple[RunResult, FakeBoard]:
    clock = VirtualClock()
    # The loop's tick 0 is due one period after it starts; the start reads take no time.
    script = joints(rig, clock) if joints else planned_joints(rig, target, rig.control.period)
    board = FakeBoard(rig, clock, script, faults or Faults())
    result = run_move(
        rig,
        board,
        clock,
        target,
        MoveOptions(runs_dir=tmp_path, board_url="fake://", **options),
        abort=abort,
        progress=progress,
    )
    return result, board


def read_meta(run_dir: Path) -> dict[str, Any]:
    meta: dict[str, Any] = json.loads((run_dir / "meta.json").read_text())
    return meta


def samples(run_dir: Path) -> dict[str, np.ndarray[Any, Any]]:
    lines = (run_dir / "samples.csv").read_text().splitlines()
    header = lines[0].split(",")
    rows = [line.split(",") for line in lines[1:]]
    return {
        name: np.array([row[i] for row in rows], dtype=object if name == "phase" else float)
        for i, name in enumerate(header)
    }


def test_a_tracked_move_completes_on_target_with_the_whole_record(
    rig: RigConfig, tmp_path: Path
) -> None:
    result, board = move(rig, tmp_path)
    assert (result.status, result.exit_code, result.reason) == ("completed", 0, "")
    run_dir = result.run_dir
    assert run_dir.parent == tmp_path and run_dir.name.endswith("-prototype")
    meta = read_meta(run_dir)
    assert meta == result.meta
    assert meta["status"] == "completed" and meta["outputs_zeroed"] is True
    assert meta["rig"] == "prototype" and meta["board"] == "fake://"
    assert meta["config"] == rig.raw and meta["mode"] == "feedforward"
    assert meta["target"] == {"x_m": THESIS.x_m, "y_m": THESIS.y_m}
    assert meta["start"]["theta_rad"] == pytest.approx(0.0, abs=1e-12)
    assert meta["start"]["xoa_m"] == pytest.approx(rig.geometry.xoa_home)
    assert meta["start"]["samples"] == rig.control.start_samples
    # the scripted joints end on the plan, so the picture lands on the camera
    assert meta["error_pu"]["x"] == pytest.approx(0.0, abs=1e-6)
    assert meta["error_pu"]["y"] == pytest.approx(0.0, abs=1e-6)
    assert meta["final"] is not None and meta["final"]["samples"] == 10
    assert meta["reached"]["theta"] == pytest.approx(1.0)
    timing = meta["timing"]
    table_ticks, settle_ticks = 361, 100
    assert (timing["table_ticks"], timing["settle_ticks"]) == (table_ticks, settle_ticks)
    assert timing["ticks"] == table_ticks + settle_ticks
    assert timing["period_s"] == 0.01 and timing["clock"] == "VirtualClock"
    assert (timing["overruns"], timing["skipped_periods"]) == (0, 0)
    figures: dict[str, object] = dict(timing)  # the percentiles' keys are made by pattern
    for key in ("lateness", "read", "compute", "write"):
        for stat in ("p50", "p99", "max"):
            assert figures[f"{key}_{stat}_s"] == 0.0  # virtual time does not pass inside a tick
    assert meta["rt"]["gc_frozen"] is True
    # every tick is on disk, in the contract's columns
    s = samples(run_dir)
    assert list(s)[:10] == list(SPEC_COLUMNS)
    assert len(s["t_s"]) == table_ticks + settle_ticks
    assert s["k"].tolist() == list(range(table_ticks + settle_ticks))
    assert s["t_s"] == pytest.approx(s["k"] * 0.01)
    assert list(s["phase"]).count("move") == table_ticks
    # what was written is what the record says, and the settle is at 0 V
    written = np.array(board.writes)
    assert written[:, 1] == pytest.approx(s["ao0_v"]) and written[:, 2] == pytest.approx(s["ao1_v"])
    assert np.all(s["ao0_v"][table_ticks:] == 0) and np.all(s["ao1_v"][table_ticks:] == 0)
    assert board.zeros >= 1
    # the feedforward plays the table
    table = np.loadtxt(run_dir / "table.csv", delimiter=",", skiprows=1)
    assert s["ao0_v"][:table_ticks] == pytest.approx(table[:, 14])
    assert s["ao1_v"][:table_ticks] == pytest.approx(table[:, 15])
    # the joints in SI follow the pot volts through the sensor gains
    assert s["theta_rad"] == pytest.approx(s["ai1_v"] * rig.theta.sensor_gain, abs=1e-9)
    for name in TABLE_FILES + AD_FILES:
        column = np.loadtxt(run_dir / "legacy" / name)
        assert column.shape == (table_ticks,), name
    ch1 = np.loadtxt(run_dir / "legacy" / "ch1.txt")
    assert ch1 == pytest.approx(s["ai1_v"][:table_ticks], abs=1e-6)


def test_meta_says_running_and_samples_reach_disk_during_the_move(
    rig: RigConfig, tmp_path: Path
) -> None:
    seen: dict[str, Any] = {}

    def peek(p: Progress) -> None:
        if p.stage == "move" and p.tick == 200 and p.run_dir:
            time.sleep(0.8)  # wall time: the writer thread flushes every 0.5 s
            run_dir = Path(p.run_dir)
            seen["meta"] = read_meta(run_dir)
            seen["rows"] = len((run_dir / "samples.csv").read_text().splitlines()) - 1

    result, _ = move(rig, tmp_path, progress=peek)
    assert result.status == "completed"
    assert seen["meta"]["status"] == "running"
    assert seen["meta"]["outputs_zeroed"] is False
    assert seen["meta"]["timing"]["period_s"] == 0.01
    assert 150 <= seen["rows"] <= 201


def test_pid_mode_adds_the_correction_and_holds_the_set_point_while_settling(
    rig: RigConfig, tmp_path: Path
) -> None:
    home = home_pose(rig)
    offset = 0.004  # the joints lag the plan by 4 mrad: the PID pushes

    def lagging(rig: RigConfig, _clock: VirtualClock) -> Joints:
        plan = planned_joints(rig, THESIS, rig.control.period)
        return lambda t: (plan(t)[0] + offset if t > 0.05 else home.theta, plan(t)[1])

    result, _ = move(rig, tmp_path, lagging, mode="pid")
    assert result.status == "completed"
    s = samples(result.run_dir)
    meta = read_meta(result.run_dir)
    assert meta["mode"] == "pid" and meta["pid"]["theta"]["kp"] == rig.theta.pid.kp
    settle = s["phase"] == "settle"
    # during the settle the feedforward is 0 V: all of theta's command is the PID's
    assert np.all(s["u_theta_v"][settle] < -rig.theta.pid.kp * offset * 0.99)
    assert s["ao0_v"][settle] == pytest.approx(np.clip(s["u_theta_v"][settle] / 2, -5, 5))


def test_feedforward_and_pid_differ_only_by_the_correction(rig: RigConfig, tmp_path: Path) -> None:
    ff, _ = move(rig, tmp_path / "ff")
    pid, _ = move(rig, tmp_path / "pid", mode="pid")
    a, b = samples(ff.run_dir), samples(pid.run_dir)
    # tracking exactly, the joints land at once: the pid's settle ends after the final
    # pose's window, the feedforward's runs its whole settle time
    landed = read_meta(pid.run_dir)["settle"]
    assert landed["ended"] == "landed" and landed["time_s"] == pytest.approx(0.1)
    assert "settle" not in read_meta(ff.run_dir)
    # following the plan exactly, both end on it: well within a count of each pot
    for run in (ff, pid):
        counts = read_meta(run.run_dir)["error_counts"]
        assert abs(counts["theta"]) < 0.5 and abs(counts["xoa"]) < 0.5
    n = len(b["t_s"])
    assert n == rig.control.move_time / rig.control.period + 1 + 10 < len(a["t_s"])
    # the correction is rounding and the derivative filter's lag behind the plan's
    # velocity: less than one D/A count in motor volts
    count = (rig.daq.ao_range[1] - rig.daq.ao_range[0]) / 2**rig.daq.ao_bits * rig.daq.amp_gain
    assert b["u_theta_v"] == pytest.approx(a["u_theta_v"][:n], abs=count)
    assert b["u_xoa_v"] == pytest.approx(a["u_xoa_v"][:n], abs=count)


def assert_kept_until(result: RunResult, board: FakeBoard, ticks: int) -> dict[str, Any]:
    """Outputs zeroed, record on disk up to tick `ticks` (exclusive)."""
    meta = read_meta(result.run_dir)
    assert meta["outputs_zeroed"] is True and board.zeros >= 1
    s = samples(result.run_dir)
    assert len(s["t_s"]) == ticks
    assert meta["timing"]["ticks"] == ticks
    assert (result.run_dir / "legacy" / "ch0.txt").is_file()
    return meta


def test_an_a_d_failure_fails_the_move_with_the_record_kept(rig: RigConfig, tmp_path: Path) -> None:
    faults = Faults(read_error_at=rig.control.start_samples + 120)
    result, board = move(rig, tmp_path, faults=faults)
    assert (result.status, result.exit_code) == ("failed", 1)
    assert result.reason == "board error: injected A/D failure"
    meta = assert_kept_until(result, board, 120)
    assert meta["reason"] == result.reason


def test_a_d_a_failure_fails_the_move_and_records_no_output_for_that_tick(
    rig: RigConfig, tmp_path: Path
) -> None:
    result, board = move(rig, tmp_path, faults=Faults(write_error_at=50))
    assert (result.status, result.exit_code) == ("failed", 1)
    assert "injected D/A failure" in result.reason
    assert_kept_until(result, board, 51)
    s = samples(result.run_dir)
    assert math.isnan(s["ao0_v"][50]) and not math.isnan(s["ai1_v"][50])
    assert len(np.loadtxt(result.run_dir / "legacy" / "ch0.txt")) == 50


def test_zero_retried_and_outputs_zeroed_only_once_it_returned(
    rig: RigConfig, tmp_path: Path
) -> None:
    result, _ = move(rig, tmp_path / "a", faults=Faults(zero_failures=2))
    assert result.status == "completed" and result.meta["outputs_zeroed"] is True
    result, board = move(rig, tmp_path / "b", faults=Faults(zero_failures=99))
    assert (result.status, result.exit_code) == ("failed", 1)
    assert "could not be zeroed" in result.reason
    meta = read_meta(result.run_dir)
    assert meta["outputs_zeroed"] is False and board.zeros == 3


def test_a_single_stall_is_survived_and_counted(rig: RigConfig, tmp_path: Path) -> None:
    stall_read = rig.control.start_samples + 100
    result, _ = move(rig, tmp_path, faults=Faults(stall_reads=frozenset({stall_read})))
    assert result.status == "completed"
    timing = result.meta["timing"]
    assert (timing["overruns"], timing["skipped_periods"]) == (1, 2)
    assert timing["ticks"] == 461 - 2
    assert timing["read_max_s"] == pytest.approx(0.03)
    assert result.meta["error_pu"]["y"] == pytest.approx(0.0, abs=1e-6)


def test_stalls_in_a_row_abort(rig: RigConfig, tmp_path: Path) -> None:
    first = rig.control.start_samples + 100
    faults = Faults(stall_reads=frozenset(range(first, first + 5)), stall_s=0.0105)
    result, board = move(rig, tmp_path, faults=faults)
    assert (result.status, result.exit_code) == ("aborted", 1)
    assert "3 overruns in a row" in result.reason
    assert_kept_until(result, board, 103)


class StoppedOnce(VirtualClock):
    """A clock whose sleep past `at` returns `by` late: the process was stopped (SIGSTOP)."""

    def __init__(self, at: float, by: float) -> None:
        super().__init__()
        self.at, self.by = at, by

    def sleep_until(self, t: float) -> None:
        if t >= self.at > 0:
            t += self.by
            self.at = 0.0
        super().sleep_until(t)


@pytest.mark.parametrize(("stopped_s", "status"), [(0.025, "completed"), (2.0, "aborted")])
def test_a_late_wake_up_is_skipped_unless_the_gap_is_too_long(
    rig: RigConfig, tmp_path: Path, stopped_s: float, status: str
) -> None:
    clock = StoppedOnce(at=1.0, by=stopped_s)
    board = FakeBoard(rig, clock, planned_joints(rig, THESIS, rig.control.period), Faults())
    options = MoveOptions(runs_dir=tmp_path, board_url="fake://")
    result = run_move(rig, board, clock, THESIS, options)
    assert result.status == status
    meta = read_meta(result.run_dir)
    assert meta["outputs_zeroed"] is True
    timing = meta["timing"]
    # The wake-up that was skipped, or that ended the move, is the worst lateness on record.
    assert timing["lateness_max_s"] == pytest.approx(stopped_s, rel=0.01)
    assert timing["max_gap_s"] == rig.control.max_gap
    if status == "completed":
        assert (timing["overruns"], timing["skipped_periods"]) == (1, 2)
    else:
        assert re.search(r"no tick ran for 20\d\d\.\d ms .*max_gap 50 ms", result.reason)


def test_a_runaway_past_the_travel_aborts(rig: RigConfig, tmp_path: Path) -> None:
    def runaway(rig: RigConfig, _clock: VirtualClock) -> Joints:
        plan = planned_joints(rig, THESIS, rig.control.period)
        return lambda t: (plan(t)[0] + max(0.0, t - 1.0) * 2.0, plan(t)[1])

    result, board = move(rig, tmp_path, runaway)
    assert (result.status, result.exit_code) == ("aborted", 1)
    assert "theta = " in result.reason and "outside its travel" in result.reason
    meta = assert_kept_until(result, board, int(result.meta["timing"]["ticks"]))
    s = samples(result.run_dir)
    assert s["theta_rad"][-1] > rig.theta.travel[1] and math.isnan(s["ao0_v"][-1])
    assert meta["final"]["theta_rad"] > 0.5


def test_a_pot_on_its_rail_aborts(rig: RigConfig, tmp_path: Path) -> None:
    def rail(rig: RigConfig, _clock: VirtualClock) -> Joints:
        plan = planned_joints(rig, THESIS, rig.control.period)
        top = 5.0 * rig.xoa.sensor_gain + rig.xoa.sensor_offset
        return lambda t: (plan(t)[0], top if t > 2.0 else plan(t)[1])

    result, _ = move(rig, tmp_path, rail)
    assert result.status == "aborted"
    assert result.reason.startswith("xoa potentiometer reads +5.000 V")


def test_frozen_pots_abort(rig: RigConfig, tmp_path: Path) -> None:
    def frozen(rig: RigConfig, _clock: VirtualClock) -> Joints:
        plan = planned_joints(rig, THESIS, rig.control.period)
        return lambda t: plan(min(t, 1.0))

    result, board = move(rig, tmp_path, frozen)
    assert (result.status, result.exit_code) == ("aborted", 1)
    assert "both potentiometer readings unchanged for 25 ticks at t=1.2" in result.reason
    assert_kept_until(result, board, int(result.meta["timing"]["ticks"]))


def test_both_axes_stuck_on_a_slow_move_complete(rig: RigConfig, tmp_path: Path) -> None:
    # over 20 s theta's set point moves under 4 pot counts per quarter second
    result, _ = move(rig, tmp_path, lambda rig, _c: at_home(rig), move_time=20.0)
    assert result.status == "completed"
    assert result.meta["reached"] == {"theta": 0.0, "xoa": 0.0}


def test_one_axis_stuck_completes_and_says_so(rig: RigConfig, tmp_path: Path) -> None:
    home = home_pose(rig)

    def stuck(rig: RigConfig, _clock: VirtualClock) -> Joints:
        plan = planned_joints(rig, THESIS, rig.control.period)
        return lambda t: (home.theta, plan(t)[1])

    result, _ = move(rig, tmp_path, stuck)
    assert result.status == "completed"
    assert result.meta["reached"]["theta"] == pytest.approx(0.0)
    assert result.meta["error_pu"]["y"] == pytest.approx(1.0)


@pytest.mark.parametrize("code", [1, EXIT_INTERRUPTED])
def test_an_abort_request_stops_at_a_tick_with_the_record_kept(
    rig: RigConfig, tmp_path: Path, code: int
) -> None:
    abort = AbortRequest()

    def at_tick_150(p: Progress) -> None:
        if p.tick == 150:
            abort.request("operator pressed stop", code)

    result, board = move(rig, tmp_path, abort=abort, progress=at_tick_150)
    assert (result.status, result.reason, result.exit_code) == (
        "aborted",
        "operator pressed stop",
        code,
    )
    assert_kept_until(result, board, 151)


def test_an_unreachable_target_is_refused_before_anything(rig: RigConfig, tmp_path: Path) -> None:
    with pytest.raises(UnreachableError):
        move(rig, tmp_path, lambda rig, _c: at_home(rig), target=Target(0.0, 0.06))
    assert list(tmp_path.iterdir()) == []


def test_a_declined_move_writes_nothing(rig: RigConfig, tmp_path: Path) -> None:
    shown: list[PlannedMove] = []

    def decline(planned: PlannedMove) -> bool:
        shown.append(planned)
        return False

    clock = VirtualClock()
    board = FakeBoard(rig, clock, at_home(rig))
    with pytest.raises(MoveCancelledError):
        run_move(rig, board, clock, THESIS, MoveOptions(runs_dir=tmp_path, confirm=decline))
    assert board.writes == [] and list(tmp_path.iterdir()) == []
    assert shown[0].table.trajectory.ticks == 361
    assert shown[0].start.pose.xoa == pytest.approx(rig.geometry.xoa_home)


def test_a_start_pot_on_its_rail_is_refused(rig: RigConfig, tmp_path: Path) -> None:
    low = -5.0 * rig.theta.sensor_gain
    with pytest.raises(UnreachableError, match=r"theta potentiometer reads -5\.000 V"):
        move(rig, tmp_path, lambda rig, _c: lambda _t: (low, rig.geometry.xoa_home))
    assert list(tmp_path.iterdir()) == []


def test_an_unexpected_exception_is_recorded_then_raised(rig: RigConfig, tmp_path: Path) -> None:
    def broken(p: Progress) -> None:
        if p.tick == 40:
            raise ZeroDivisionError("bug in a callback")

    with pytest.raises(ZeroDivisionError):
        move(rig, tmp_path, progress=broken)
    (run_dir,) = tmp_path.iterdir()
    meta = read_meta(run_dir)
    assert meta["status"] == "failed" and "ZeroDivisionError" in meta["reason"]
    assert meta["outputs_zeroed"] is True


def test_a_service_thread_runs_the_move_and_another_thread_aborts_it(
    rig: RigConfig, tmp_path: Path
) -> None:
    abort = AbortRequest()
    latest: list[Progress] = []
    at_100, resume = threading.Event(), threading.Event()

    def store(p: Progress) -> None:
        latest.append(p)
        if p.tick == 100:
            at_100.set()
            resume.wait(10)

    results: list[RunResult] = []
    worker = threading.Thread(
        target=lambda: results.append(move(rig, tmp_path, abort=abort, progress=store)[0])
    )
    worker.start()
    assert at_100.wait(10)
    snapshot = latest[-1]  # read from this thread while the loop waits
    assert (snapshot.stage, snapshot.tick, snapshot.ticks) == ("move", 100, 461)
    assert snapshot.run_dir is not None and Path(snapshot.run_dir).is_dir()
    abort.request("stop requested by a client")
    resume.set()
    worker.join(10)
    (result,) = results
    assert (result.status, result.reason) == ("aborted", "stop requested by a client")
    assert result.meta["timing"]["ticks"] == 101
    assert latest[-1].stage == "done" and latest[-1].status == "aborted"
