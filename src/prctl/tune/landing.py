"""How close `--mode pid` lands: one move on the simulated board, measured in A/D counts.

The same study backs `scripts/pid_landing.py` (a grid of set points × plants × noise
levels, printed) and the test that the gains from each plant's model land every set
point within 2 counts: so the figures printed and the figures asserted are one
computation. Virtual time, fixed seeds: a move takes a fraction of a second.
"""

from __future__ import annotations

import tempfile
from dataclasses import dataclass
from pathlib import Path

from prctl.boards.registry import open_board
from prctl.clock import VirtualClock
from prctl.config import RigConfig, load_rig, with_plant
from prctl.records.schema import Mode
from prctl.runner import MoveOptions, Target, run_move
from prctl.tune.gains import model_gains, with_gains

INCH = 0.0254
#: per rig, set points (in) inside both axes' travel for the shipped move time
TARGETS: dict[str, tuple[tuple[float, float], ...]] = {
    "prototype": (
        (0.1378, 0.1378),
        (0.2, -0.1),
        (-0.15, 0.25),
        (0.05, -0.3),
        (0.3, 0.05),
        (-0.2, -0.15),
        (0.25, 0.3),
        (-0.05, 0.1),
    ),
    "model": (
        (1.0, 1.0),
        (1.5, -1.0),
        (-1.0, 2.0),
        (0.5, -2.5),
        (0.5, 1.5),
        (-1.5, -0.5),
        (1.0, 2.5),
        (-0.5, -0.5),
    ),
}
#: each plant overlay and the rig it describes a motor of
PLANTS = {"prototype-tables": "prototype", "prototype-a": "prototype", "model-tables": "model"}
#: within this many A/D counts of its plan a joint has landed (the done-when of issue 17)
LANDED_COUNTS = 2.0


@dataclass(frozen=True)
class Landing:
    status: str
    #: final minus planned, in A/D counts, per joint
    theta_counts: float
    xoa_counts: float
    #: the picture point's error per unit (None where the target is 0)
    error_x: float | None
    error_y: float | None
    #: how the settle ended (`landed`, `time_limit`; None in feedforward mode) and when
    settle: str | None
    settle_s: float | None

    @property
    def worst_counts(self) -> float:
        return max(abs(self.theta_counts), abs(self.xoa_counts))

    @property
    def worst_pu(self) -> float:
        return max(abs(e) for e in (self.error_x, self.error_y, 0.0) if e is not None)

    @property
    def stuck(self) -> bool:
        """A joint stopped (stick-slipped to a stop) more than `LANDED_COUNTS` off its plan."""
        return self.status != "completed" or self.worst_counts > LANDED_COUNTS


def model_tuned(plant: str) -> RigConfig:
    """The plant's rig as `prctl tune --plant` writes it: the plant's motor values (so
    the feedforward table is the plant's too) and the gains from them."""
    rig = with_plant(load_rig(PLANTS[plant]), plant)
    return with_gains(rig, model_gains(rig))


def land(rig: RigConfig, url: str, target: tuple[float, float], mode: Mode = "pid") -> Landing:
    """One move to `target` (in) on the sim:// `url`, in virtual time."""
    clock = VirtualClock()
    options_target = Target(target[0] * INCH, target[1] * INCH)
    with tempfile.TemporaryDirectory() as runs, open_board(url, rig, clock) as board:
        result = run_move(rig, board, clock, options_target, MoveOptions(mode, runs_dir=Path(runs)))
    meta = result.meta
    counts = meta.get("error_counts") or {"theta": None, "xoa": None}
    settle = meta.get("settle")
    inf = float("inf")
    return Landing(
        status=str(result.status),
        theta_counts=inf if counts["theta"] is None else counts["theta"],
        xoa_counts=inf if counts["xoa"] is None else counts["xoa"],
        error_x=meta["error_pu"]["x"],
        error_y=meta["error_pu"]["y"],
        settle=None if settle is None else settle["ended"],
        settle_s=None if settle is None else settle["time_s"],
    )
