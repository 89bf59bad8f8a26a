"""`prctl serve`: the service that owns a rig's board and takes moves over a socket.

Run by systemd as `prctl@RIG.service` (see systemd/README.md), or by hand; stop it
with SIGTERM or Ctrl-C, or SIGHUP, SIGQUIT, SIGUSR1, SIGUSR2, SIGALRM, SIGPIPE (a
running move is aborted, its record kept, outputs zeroed; exit 0).
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from prctl.cli import moving, options


def serve(
    rig: Annotated[str, typer.Option("--rig", help=options.RIG_HELP)],
    board: moving.BoardOption = None,
    socket_path: Annotated[
        Path | None,
        typer.Option(
            "--socket",
            help="socket to listen on when systemd passes none (default /run/prctl/RIG.sock)",
        ),
    ] = None,
    runs_dir: Annotated[
        Path, typer.Option("--runs-dir", help="where run directories are made")
    ] = Path("runs"),
    rt_priority: moving.RtPriorityOption = None,
    no_rt: moving.NoRtOption = False,
) -> None:
    """Serve the rig: moves, status, abort, zero and runs over a Unix socket (docs/design.md §9)."""
    import logging

    from prctl.records.writer import check_runs_dir
    from prctl.service.client import rig_socket
    from prctl.service.controller import MoveSettings
    from prctl.service.daemon import serve as run_service

    logging.basicConfig(level=logging.INFO, format="%(message)s")
    config = options.rig(rig)
    priority = options.rt_priority(rt_priority, no_rt)
    url = options.board_url(board, config)
    check_runs_dir(runs_dir, config.name)
    run_service(
        config,
        url,
        socket_path or rig_socket(rig),
        MoveSettings(runs_dir=runs_dir, board_url=url.text, rt_priority=priority),
    )
