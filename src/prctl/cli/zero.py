"""`prctl zero`: drive every D/A output of a board to 0 V (docs/design.md §9; the stop hook).

The systemd unit runs `prctl zero --rig %i` after the service ends, so without
`--board` the rig's own board is zeroed; without `--rig` the rig is `prototype`, found
in $PRCTL_CONFIG_DIR, /etc/prctl, then the shipped configs, like every rig name.
"""

from __future__ import annotations

from typing import Annotated

import typer

from prctl.cli import options


def zero(
    board: Annotated[
        str | None,
        typer.Option("--board", help="board URL (default: the rig's board, e.g. uldaq://)"),
    ] = None,
    rig: Annotated[
        str,
        typer.Option("--rig", help="the rig whose board and channels to use; " + options.RIG_HELP),
    ] = "prototype",
) -> None:
    """Drive every D/A output of the board to 0 V."""
    from prctl.boards import open_board
    from prctl.clock import MonotonicClock

    config = options.rig(rig)
    url = options.board_url(board, config).text
    opened = open_board(url, config, MonotonicClock())
    opened.close()  # close zeroes every output first: the one thing this command is for
    typer.echo(f"{url}: every D/A output at 0 V ({opened.info.describe()})")
