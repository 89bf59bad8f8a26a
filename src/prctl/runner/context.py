"""One run as every part of playing it sees it, fixed once the table is confirmed.

`run_table` builds it after the confirmation and hands it on whole: the player that
runs the table (today the fixed-rate loop and its `MoveTick`), the record it writes
(`open_record`) and the outcome assembled at the end (`ending`) read the same values
instead of each taking its own list of them. A second way to play a table (polling rows
a board recorded) takes the same context, opens the same record and ends the same way.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

from prctl.boards.base import Board
from prctl.clock import Clock
from prctl.config import RigConfig
from prctl.records.meta import initial_meta
from prctl.records.recording import Recording
from prctl.records.schema import IdentifyMeta, Kind, Meta
from prctl.runner.abort import AbortRequest
from prctl.runner.control import ControlLaw
from prctl.runner.move_types import MoveOptions, PlannedMove
from prctl.runner.pacing import PacingChoice
from prctl.runner.progress import ProgressCallback


@dataclass(frozen=True)
class RunContext:
    """The rig, the board and its clock, the confirmed plan, how to run it, and who may
    stop it or watch it."""

    rig: RigConfig
    board: Board
    clock: Clock
    planned: PlannedMove
    options: MoveOptions
    abort: AbortRequest
    #: called from the player's thread (`ProgressCallback`)
    notify: ProgressCallback
    #: what meta.json says the run is, and for an identify run how its excitation was made
    kind: Kind = "move"
    identify: IdentifyMeta | None = None
    #: per table tick, where frozen pots mean a dead sensor (None: a move's rule,
    #: see `SafetyMonitor`; a function of the tick for a law that decides as it goes)
    must_move: Sequence[bool] | Callable[[int], bool] | None = None
    #: a law that reacts to its readings beyond a PID (the identification experiment's),
    #: on a schedule as long as the table (None: the mode's law on the table)
    law: ControlLaw | None = None
    #: who keeps the time, decided before the confirmation (None: the host, unasked)
    pacing: PacingChoice | None = None

    @property
    def settle_ticks(self) -> int:
        return settle_ticks(self.rig)

    @property
    def ticks(self) -> int:
        """The most ticks the run may record: the table's, then the settle's."""
        return self.planned.table.trajectory.ticks + self.settle_ticks

    def running_meta(self) -> Meta:
        """meta.json as the run starts (`running`)."""
        planned = self.planned
        return initial_meta(
            rig=self.rig,
            board=self.board,
            board_url=self.options.board_url,
            clock=self.clock,
            target=planned.target.as_meta(),
            start=planned.start.as_meta(),
            table=planned.table,
            mode=self.options.mode,
            settle_ticks=self.settle_ticks,
            kind=self.kind,
            identify=self.identify,
            pacing=None if self.pacing is None else self.pacing.as_meta(),
        )

    def open_record(self) -> Recording:
        """The run's record, started (`RecordError` when the disk cannot take it)."""
        return Recording.open(
            self.options.runs_dir,
            self.rig.name,
            self.planned.table,
            self.running_meta(),
            self.ticks,
        )


def settle_ticks(rig: RigConfig) -> int:
    """The periods of the settle that follows a table."""
    control = rig.control
    return round(control.settle_time / control.period)
