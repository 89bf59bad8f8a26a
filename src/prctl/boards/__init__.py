"""Board backends behind one interface, chosen by URL scheme (see `open_board`).

Laid out as pyserial lays out its URL handlers: what every backend shares sits at this
level (`base`: the `Board` interface, its clamp and the zero-with-retries routine;
`registry`: URL parsing and the scheme-to-package table; `url_options`: quantities in
query strings; `hints`: the udev/group advice; `discover`: what `prctl boards` lists),
and each scheme is one package (`sim`, `mcc`, `serial`) exposing `FORM`, `OPTIONS` and
`open_board`. The registry imports a package only when its scheme is opened, so
`prctl --help` and `sim://` never load uldaq or pyserial, and no backend imports
another's modules (the serial emulator puts the `sim` board behind its converters).
"""

from prctl.boards.base import Board, BoardInfo, Inputs
from prctl.boards.registry import open_board, parse_board_url

__all__ = ["Board", "BoardInfo", "Inputs", "open_board", "parse_board_url"]
