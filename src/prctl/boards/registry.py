"""Board URLs and the backends behind their schemes, as pyserial's `serial_for_url`.

Adding a backend is one package and one line in `BACKENDS` (the scheme and the package);
nothing outside the package names its scheme. At its top level the package exposes
what `prctl.boards.backend.Backend` lists:

- `FORM`: the URL form it expects, quoted in error messages;
- `OPTIONS`: the query options it accepts (any other is refused here, with `FORM`);
- `CAPABILITIES`: a `Capabilities`, what its boards can do beyond the `Board` interface;
- `check_url(url, rig)`: refuse a bad URL in one `BoardUrlError` line without opening
  anything, as `check-config` and `run` do before the start pose is read;
- `open_board(url, rig, clock) -> Board`: open, check against the rig and zero the board;
- `discover(rig) -> list[FoundBoard]`: what `prctl boards` lists for the scheme, opening
  nothing; when nothing can be listed, one entry without a URL saying why.

A package is imported only when a URL of its scheme is used (or `prctl boards` lists
them all), and imports its vendor library only inside the calls that need it, so the
simulator and `prctl --help` never load uldaq or pyserial.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, cast
from urllib.parse import parse_qsl, urlsplit

from prctl.boards.backend import Capabilities
from prctl.errors import BoardUrlError
from prctl.text import shown

if TYPE_CHECKING:
    from prctl.boards.backend import Backend, FoundBoard
    from prctl.boards.base import Board
    from prctl.clock import Clock
    from prctl.config import RigConfig

#: scheme -> the package implementing it, in the order `prctl boards` lists them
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


def backend(scheme: str) -> Backend:
    """The package behind a scheme `BACKENDS` holds."""
    return cast("Backend", importlib.import_module(BACKENDS[scheme]))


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
    handler = backend(scheme)
    unknown = sorted(set(options) - handler.OPTIONS)
    if unknown:
        raise BoardUrlError(
            f"board URL {shown(text)}: unknown option {shown(unknown[0])}; expected {handler.FORM}"
        )
    return BoardUrl(text=text, scheme=scheme, path=parts.netloc + parts.path, options=options)


def check_board_url(text: str, rig: RigConfig) -> BoardUrl:
    """A board URL with its options checked against `rig`, short of opening the board."""
    url = parse_board_url(text)
    backend(url.scheme).check_url(url, rig)
    return url


def open_board(url: str | BoardUrl, rig: RigConfig, clock: Clock) -> Board:
    """Open the board a URL names, for a rig, on a clock (the simulator follows it)."""
    parsed = url if isinstance(url, BoardUrl) else parse_board_url(url)
    return backend(parsed.scheme).open_board(parsed, rig, clock)


def capabilities(url: str | BoardUrl) -> Capabilities:
    """What the board a URL names can do; a URL of no scheme here (a record written
    elsewhere) is taken for hardware, its options unchecked."""
    scheme = url.scheme if isinstance(url, BoardUrl) else url.split(":", 1)[0].lower()
    return backend(scheme).CAPABILITIES if scheme in BACKENDS else Capabilities()


def schemes_that(can: Callable[[Capabilities], bool]) -> list[str]:
    """The schemes whose boards have a capability (`lambda c: c.follows_clock`)."""
    return [scheme for scheme in BACKENDS if can(backend(scheme).CAPABILITIES)]


def discover(rig: RigConfig) -> list[FoundBoard]:
    """What `prctl boards` lists: each backend's boards, checked against `rig`."""
    return [found for scheme in BACKENDS for found in backend(scheme).discover(rig)]
