"""The values one run is told and tells: where to go, how, what it plays and what came of it.

Kept apart from `move` so that the command line, the service and `identify` can build and
read them without the loop's imports.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from prctl.plan.inverse_model import CommandTable
from prctl.records.schema import IdentifyMeta, Meta, Mode, Pacing, RunStatus, TargetMeta
from prctl.runner.start import StartPose

if TYPE_CHECKING:
    from prctl.runner.control import ControlLaw


@dataclass(frozen=True)
class Target:
    """The picture point to bring under the camera, in the picture's frame (m)."""

    x_m: float
    y_m: float
    #: as the operator typed them (`3.5 mm`), so results are shown in their unit
    x_text: str = ""
    y_text: str = ""

    def as_meta(self) -> TargetMeta:
        meta: TargetMeta = {"x_m": self.x_m, "y_m": self.y_m}
        if self.x_text and self.y_text:
            meta["x"], meta["y"] = self.x_text, self.y_text
        return meta


@dataclass(frozen=True)
class PlannedMove:
    """What the operator confirms: where the rig is, and the table it will play."""

    start: StartPose
    table: CommandTable
    target: Target
    mode: Mode


@dataclass(frozen=True)
class MoveOptions:
    mode: Mode = "feedforward"
    move_time: float | None = None
    #: who keeps the time (`runner.pacing`): auto takes the board when it can pace
    pacing: Pacing = "auto"
    rt_priority: int | None = None
    runs_dir: Path = Path("runs")
    board_url: str = ""
    #: asked after planning; False cancels (nothing moved). None: no question.
    confirm: Callable[[PlannedMove], bool] | None = None
    #: native ids of the caller's threads that serve the move (e.g. its view): with
    #: `rt_priority` they run at SCHED_FIFO just below the loop for the move's duration
    helper_threads: tuple[int, ...] = ()


@dataclass(frozen=True)
class RunResult:
    status: RunStatus
    reason: str
    exit_code: int
    run_dir: Path
    meta: Meta = field(repr=False)


@dataclass(frozen=True)
class Prepared:
    """What a run plays, made once the start pose is known: its table and picture point,
    for an identify run how its excitation was made and, per table tick, where frozen
    pots mean a dead sensor (None: a move's rule, see `SafetyMonitor`; a function of the
    tick for a law that decides as it goes).

    `law`: a run whose commands react to its readings beyond a PID (the identification
    experiment's) brings its own, on a schedule as long as the table; None: the mode's
    law on the table. Such a law may fill in `identify` as it plays: the final meta.json
    carries it as it stands at the end.
    """

    table: CommandTable
    target: Target
    identify: IdentifyMeta | None = None
    must_move: Sequence[bool] | Callable[[int], bool] | None = None
    law: ControlLaw | None = None
