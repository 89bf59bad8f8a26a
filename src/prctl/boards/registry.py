"""Board URLs and the backends behind their schemes, as pyserial's `serial_for_url`.

A backend package is imported only when its scheme is opened, so the simulator and
`prctl --help` never need a vendor driver. Each backend package (`sim`, `mcc`, `serial`) exposes:

- `FORM`: the URL form it expects, quoted in error messages;
- `OPTIONS`: the query options it accepts;
- `open_board(url: BoardUrl, rig: RigConfig, clock: Clock) -> Board`.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Protocol, cast
from urllib.parse import parse_qsl, urlsplit

from prctl.errors import BoardUrlError
from prctl.text import shown

if TYPE_CHECKING:
    from prctl.boards.base import Board
    from prctl.clock import Clock
    from prctl.config import RigConfig

#: scheme -> module implementing it
BACKENDS: dict[str, str] = {
    "sim": "prctl.boards.sim",
    "uldaq": "prctl.boards.mcc",
    "serial": "prctl.boards.serial",
}


@dataclass(frozen=True)
class BoardUrl:
    """A parsed board URL: `scheme://path?key=value&...`."""

    text: str
    scheme: str
    path: str
    options: dict[str, str] = field(default_factory=dict)


class _Backend(Protocol):
    FORM: str
    OPTIONS: frozenset[str]

    def open_board(self, url: BoardUrl, rig: RigConfig, clock: Clock) -> Board: ...


def parse_board_url(text: str) -> BoardUrl:
    """Split a board URL, refusing unknown schemes and options with the expected form."""
    known = ", ".join(f"{s}://" for s in BACKENDS)
    if "://" not in text:
        raise BoardUrlError(f"board URL {shown(text)} has no scheme; expected one of {known}")
    parts = urlsplit(text)
    scheme = parts.scheme.lower()
    if scheme not in BACKENDS:
        raise BoardUrlError(
            f"board URL {shown(text)}: unknown scheme {shown(scheme)}; expected one of {known}"
        )
    pairs = parse_qsl(parts.query, keep_blank_values=True, strict_parsing=False)
    options: dict[str, str] = {}
    for key, value in pairs:
        if key in options:
            raise BoardUrlError(f"board URL {shown(text)}: option {shown(key)} given twice")
        options[key] = value
    backend = _backend(scheme)
    unknown = sorted(set(options) - backend.OPTIONS)
    if unknown:
        raise BoardUrlError(
            f"board URL {shown(text)}: unknown option {shown(unknown[0])}; expected {backend.FORM}"
        )
    return BoardUrl(text=text, scheme=scheme, path=parts.netloc + parts.path, options=options)


def _backend(scheme: str) -> _Backend:
    return cast(_Backend, importlib.import_module(BACKENDS[scheme]))


def open_board(url: str | BoardUrl, rig: RigConfig, clock: Clock) -> Board:
    """Open the board a URL names, for a rig, on a clock (the simulator follows it)."""
    parsed = url if isinstance(url, BoardUrl) else parse_board_url(url)
    return _backend(parsed.scheme).open_board(parsed, rig, clock)
