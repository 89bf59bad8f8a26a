"""Running a whole move on the fake board in virtual time, and reading its record back.

Shared by test_runner_move.py, test_runner_move_aborts.py and test_records_recording.py;
their `rig` fixture is in conftest.py.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from prctl.clock import VirtualClock
from prctl.config import RigConfig
from prctl.plan.moveplan import home_pose, plan_table
from prctl.runner import AbortRequest, MoveOptions, Progress, RunResult, Target, run_move
from tests.unit.fakeboard import FakeBoard, Faults, Joints

IN = 0.0254
THESIS = Target(0.1378 * IN, 0.1378 * IN)  # TRQJOHN.C's set point, 35/254 in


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
