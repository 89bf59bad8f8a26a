"""Board backends behind one interface, chosen by URL scheme (see `open_board`).

Laid out as pyserial lays out its URL handlers: what every backend shares sits at this
level (`base`: the `Board` interface, its clamp, the zero-with-retries routine and the
sentence an error gets once the outputs were zeroed; `backend`: what a backend package
exposes and can be asked before it opens; `registry`: URL parsing, the scheme-to-package
table and the only calls into the packages; `url_options`: quantities in query strings;
`hints`: the udev/group advice), and each scheme is one package (`sim`, `mcc`, `serial`)
owning all of it: the URL's form and checks, opening, what `prctl boards` lists, its
capabilities. The registry imports a package only when its scheme is used, so
`prctl --help` and `sim://` never load uldaq or pyserial, and no backend imports
another's modules but the serial emulator, which puts the `sim` board behind its
converters.
"""

from prctl.boards.base import Board, BoardInfo, Inputs
from prctl.boards.registry import open_board, parse_board_url

__all__ = ["Board", "BoardInfo", "Inputs", "open_board", "parse_board_url"]
