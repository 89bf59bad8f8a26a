"""What a board backend package exposes, so that the registry is the only caller of it.

A backend owns everything about its URL scheme: the form and options, checking them
before anything opens, opening, the listing `prctl boards` prints, and what it can do
beyond the `Board` interface (`Capabilities`). The rest of prctl asks the registry,
which asks the package through `Backend`; nothing else looks at a scheme.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

from prctl.boards.paced import NO_PACER

if TYPE_CHECKING:
    from prctl.boards.base import Board
    from prctl.boards.registry import BoardUrl
    from prctl.clock import Clock
    from prctl.config import RigConfig


@dataclass(frozen=True)
class Capabilities:
    """What a backend's boards can do beyond the `Board` interface, known before one opens.

    One field per capability, its default what real hardware does, so that a backend
    which says nothing is taken for hardware, and a new capability is one field here
    and a value in the backends that have it.
    """

    #: it drives no hardware: prompts and summaries call it simulated, not REAL HARDWARE
    simulated: bool = False
    #: it follows the clock it is opened with (it integrates its plant up to `now()`),
    #: so a `VirtualClock` can drive it (`--virtual-time`); hardware keeps real time
    follows_clock: bool = False
    #: it may play a table on the board's own clock (`prctl.boards.paced`); whether an
    #: opened board can, at a given rate, is its `pacing_refusal`
    pacing: bool = False


@dataclass(frozen=True)
class FoundBoard:
    """One line of `prctl boards`: a board `url` opens, or (url None) why none of a kind can."""

    kind: str
    url: str | None
    description: str
    problem: str | None = None
    #: None when the board can play a table on its own clock (`prctl.boards.paced`),
    #: else why not (`prctl boards` shows it)
    cannot_pace: str | None = NO_PACER


class Backend(Protocol):
    """A backend package's top level (the registry's docstring says what each name does)."""

    FORM: str
    OPTIONS: frozenset[str]
    CAPABILITIES: Capabilities

    def check_url(self, url: BoardUrl, rig: RigConfig) -> None: ...

    def open_board(self, url: BoardUrl, rig: RigConfig, clock: Clock) -> Board: ...

    def discover(self, rig: RigConfig) -> list[FoundBoard]: ...
