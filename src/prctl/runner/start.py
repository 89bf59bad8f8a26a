"""The start pose (docs/design.md §7.1): the potentiometers read many times and averaged."""

from __future__ import annotations

from dataclasses import dataclass

from prctl.boards.base import Board
from prctl.config import RigConfig
from prctl.errors import MoveCancelledError, UnreachableError
from prctl.plan.planner import Pose
from prctl.records.schema import StartMeta
from prctl.runner.abort import AbortRequest
from prctl.runner.sensors import THETA_POT, XOA_POT, pose_from_volts, pot_in_range


@dataclass(frozen=True)
class StartPose:
    pose: Pose
    theta_volts: float
    xoa_volts: float
    samples: int

    def as_meta(self) -> StartMeta:
        return {
            "theta_rad": self.pose.theta,
            "xoa_m": self.pose.xoa,
            "theta_pot_v": self.theta_volts,
            "xoa_pot_v": self.xoa_volts,
            "samples": self.samples,
        }


def measure_start(rig: RigConfig, board: Board, abort: AbortRequest) -> StartPose:
    """Average `rig.control.start_samples` reads; refuses a pot on its rail (exit 2)."""
    n = rig.control.start_samples
    theta_sum = xoa_sum = 0.0
    for _ in range(n):
        if abort.is_set():
            raise MoveCancelledError(f"{abort.reason}; nothing moved")
        volts = board.read_inputs()
        theta_sum += volts[THETA_POT]
        xoa_sum += volts[XOA_POT]
    theta_volts, xoa_volts = theta_sum / n, xoa_sum / n
    for name, value in (("theta", theta_volts), ("xoa", xoa_volts)):
        if not pot_in_range(rig, value):
            raise UnreachableError(
                f"the {name} potentiometer reads {value:+.3f} V at the start, at the A/D's "
                "limit: the position is unknown; bring the rig inside its range first",
                sample=0,
            )
    return StartPose(pose_from_volts(rig, theta_volts, xoa_volts), theta_volts, xoa_volts, n)
