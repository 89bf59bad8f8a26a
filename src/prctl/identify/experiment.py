"""The identification experiment as a run: the excitation played by the move's runner.

The excitation becomes a command table whose "planned" joints are the config model's
prediction of the experiment (so `prctl plot` shows planned against measured, and the
fit's starting point is visible) and whose picture point is the tip itself (target 0, 0:
there is no picture to bring under the camera). The runner then gives it everything a
move has: confirmation, travel, pot-range and deadline checks, faults, signals, zeroing
and the record, marked `kind: identify` with the segments the fit needs.
"""

from __future__ import annotations

import numpy as np

from prctl.boards.base import Board
from prctl.clock import Clock
from prctl.config import RigConfig
from prctl.identify.excitation import Axis, Excitation, breakaway_dac, design
from prctl.plan.inverse_model import AxisCommand, CommandTable, FloatArray
from prctl.plan.planner import Trajectory, tip
from prctl.plant.dynamics import Drives
from prctl.plant.playback import simulate_dac
from prctl.records.schema import IdentifyMeta
from prctl.runner import AbortRequest, MoveOptions, Prepared, RunResult, Target, run_table
from prctl.runner.progress import ProgressCallback
from prctl.runner.safety import FROZEN_TICKS
from prctl.runner.start import StartPose

#: the picture point is the tip: no picture offset
TARGET = Target(0.0, 0.0)
#: commanded past this many times the config's break-away volts, a shaft moves
MUST_MOVE = 2.0


def _axis_command(
    dac: FloatArray, v: FloatArray, a: FloatArray, gearing: float, amp: float
) -> AxisCommand:
    """The motor-shaft rates of the predicted joint, and the D/A volts to play."""
    return AxisCommand(w=gearing * v, alpha=gearing * a, u=dac * amp, dac=dac, clipped=0)


def excitation_table(rig: RigConfig, start: StartPose, excitation: Excitation) -> CommandTable:
    """The excitation as a command table; its planned joints the config model's prediction."""
    period = rig.control.period
    predicted = simulate_dac(rig, start.pose, excitation.dac_theta, excitation.dac_xoa)
    theta, xoa = predicted.theta[:-1], predicted.xoa[:-1]
    path = Trajectory.differenced(
        predicted.t[:-1], theta, xoa, tip(rig.geometry, theta, xoa), period
    )
    drives = Drives.of(rig)
    amp = rig.daq.amp_gain
    return CommandTable(
        trajectory=path,
        theta=_axis_command(
            excitation.dac_theta, path.theta_v, path.theta_a, drives.theta.gearing, amp
        ),
        xoa=_axis_command(excitation.dac_xoa, path.xoa_v, path.xoa_a, drives.xoa.gearing, amp),
    )


def must_move(rig: RigConfig, excitation: Excitation) -> list[bool]:
    """Per tick, whether the driven axis has been commanded past `MUST_MOVE` times its
    config's break-away volts for the last FROZEN_TICKS: its pot must be changing then,
    unless the rig's Ts is that far above its config's."""
    driven = np.zeros(excitation.ticks, dtype=bool)
    for segment in excitation.segments:
        dac = excitation.dac_theta if segment.axis == "theta" else excitation.dac_xoa
        part = slice(segment.start, segment.stop)
        driven[part] = np.abs(dac[part]) >= MUST_MOVE * breakaway_dac(rig, segment.axis)
    # ticks k whose last FROZEN_TICKS commands were all beyond it
    run = np.convolve(driven, np.ones(FROZEN_TICKS), mode="full")[: excitation.ticks]
    return [bool(x) for x in run >= FROZEN_TICKS]


def experiment_meta(excitation: Excitation) -> IdentifyMeta:
    """What the fit needs to find each axis's ticks in the record, and how they were made."""
    return {
        "segments": [
            {"axis": s.axis, "start": s.start, "stop": s.stop} for s in excitation.segments
        ],
        "hold_scale": excitation.hold_scale,
        "breakaway_dac_v": excitation.breakaway_dac,
    }


def run_experiment(
    rig: RigConfig,
    board: Board,
    clock: Clock,
    axes: tuple[Axis, ...],
    options: MoveOptions,
    *,
    abort: AbortRequest | None = None,
    progress: ProgressCallback | None = None,
) -> RunResult:
    """Measure the start pose, design the experiment from it, and play it like a move."""

    def plan(start: StartPose) -> Prepared:
        excitation = design(rig, start.pose, axes)
        return Prepared(
            excitation_table(rig, start, excitation),
            TARGET,
            experiment_meta(excitation),
            must_move(rig, excitation),
        )

    return run_table(
        rig, board, clock, plan, options, kind="identify", abort=abort, progress=progress
    )
