"""The simulated board's faults (`fault=KIND&at=SECONDS`), for tests and drills: one table.

Each fault acts at one hook, a point every board call passes (`Hook`), from `at`
seconds after the board opened: on every call from then on, or on the first only
(`once`). A new fault is one entry in `FAULTS` (and its line in docs/design.md §9).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from enum import Enum
from typing import TYPE_CHECKING, NoReturn, Protocol

if TYPE_CHECKING:
    from prctl.config import RigConfig
    from prctl.plant import Plant

#: how long the `stall` fault blocks one board call
STALL_S = 0.03


class Hook(Enum):
    """Where in a board call a fault acts."""

    #: every read and write, before the plant catches up with the clock
    CALL = "call"
    #: the plant catching up, at the fault's instant itself (however far apart the calls)
    PLANT = "plant"
    #: an A/D read, once the plant has caught up
    READ = "read"
    #: a D/A write (zeroing too), once the plant has caught up
    WRITE = "write"


class Faulted(Protocol):
    """What a fault does to the simulated board it is in."""

    @property
    def plant(self) -> Plant: ...

    @property
    def plant_rig(self) -> RigConfig: ...

    def fail(self, what: str) -> NoReturn:
        """Raise the fault's `BoardError`: `what` failed."""
        ...

    def freeze_pots(self) -> None:
        """Hold both potentiometer readings where they are now."""

    def hold_up(self, seconds: float) -> None:
        """Block this call for `seconds` on the board's clock."""


@dataclass(frozen=True)
class FaultAction:
    hook: Hook
    act: Callable[[Faulted], None]
    #: act on the first call at the hook once due, not on every one
    once: bool = False


def _runaway(board: Faulted) -> None:
    """A load that drives theta toward its high travel limit as hard as the motor itself
    would at the full supply, stalled: no command in the D/A range holds it."""
    motor = board.plant_rig.theta.motor
    board.plant.load_theta = -motor.Kt * motor.supply / motor.R * motor.gear_ratio


#: every fault by its URL name, in the order the URL form lists them
FAULTS: dict[str, FaultAction] = {
    "ai-error": FaultAction(Hook.READ, lambda board: board.fail("the A/D read failed")),
    "ao-error": FaultAction(Hook.WRITE, lambda board: board.fail("the D/A write failed")),
    "stuck-pot": FaultAction(Hook.READ, lambda board: board.freeze_pots(), once=True),
    "runaway": FaultAction(Hook.PLANT, _runaway, once=True),
    "stall": FaultAction(Hook.CALL, lambda board: board.hold_up(STALL_S), once=True),
}
