"""The 100 Hz real-time runner: one move and its safety checks (docs/design.md §7–§9).

Use `run_move` from the command line or a service thread alike; see `prctl.runner.move`.
It stands on `prctl.plan` (the table it plays) and `prctl.records` (the record it
writes, in the shape `prctl.records.schema` owns).
"""

from prctl.runner.abort import AbortRequest, abort_on_signals
from prctl.runner.move import run_move, run_table
from prctl.runner.move_types import MoveOptions, PlannedMove, Prepared, RunResult, Target
from prctl.runner.progress import Progress

__all__ = [
    "AbortRequest",
    "MoveOptions",
    "PlannedMove",
    "Prepared",
    "Progress",
    "RunResult",
    "Target",
    "abort_on_signals",
    "run_move",
    "run_table",
]
