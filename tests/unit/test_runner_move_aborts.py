"""A move on the fake board that ends early, and the checks that must let one complete.

Every way out: A/D and D/A failures, a zero that fails, stalls and late wake-ups, a
runaway, a pot on its rail, frozen pots (and the stuck axes that still complete), an
abort request, a bug in a callback, and an abort from another thread. Each keeps the
record up to the tick it stopped at and zeroes the outputs, or says it could not.
"""

from __future__ import annotations

import math
import re
import threading
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from prctl.clock import VirtualClock
from prctl.config import RigConfig
from prctl.errors import EXIT_INTERRUPTED
from prctl.plan.moveplan import home_pose
from prctl.runner import AbortRequest, MoveOptions, Progress, RunResult, run_move
from tests.unit.fakeboard import FakeBoard, Faults, Joints
from tests.unit.fakemove import THESIS, at_home, move, planned_joints, read_meta, samples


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
