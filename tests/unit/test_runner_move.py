"""A whole move on the fake board in virtual time: the completed move and its record.

The outcome and the whole record of a tracked move, the record on disk while it runs,
feedforward against PID, and the moves refused before anything is written. The ways a
move ends early are in test_runner_move_aborts.py; the shared helpers in fakemove.py.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from prctl.clock import VirtualClock
from prctl.config import RigConfig
from prctl.errors import MoveCancelledError, UnreachableError
from prctl.plan.moveplan import home_pose
from prctl.records.legacy import AD_FILES, TABLE_FILES
from prctl.records.schema import SAMPLE_COLUMNS
from prctl.runner import MoveOptions, PlannedMove, Progress, Target, run_move
from tests.unit.fakeboard import FakeBoard, Joints
from tests.unit.fakemove import THESIS, at_home, move, planned_joints, read_meta, samples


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
    assert list(s)[:10] == list(SAMPLE_COLUMNS)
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
            run_dir = Path(p.run_dir)

            def rows() -> int:
                return len((run_dir / "samples.csv").read_text().splitlines()) - 1

            # wall time: the writer thread flushes every 0.5 s, later on a loaded machine
            deadline = time.monotonic() + 10
            while rows() < 150 and time.monotonic() < deadline:
                time.sleep(0.05)
            seen["meta"] = read_meta(run_dir)
            seen["rows"] = rows()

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
