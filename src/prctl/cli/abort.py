"""`prctl abort`: stop the service's running move (outputs zeroed, record kept)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from prctl.cli import options


def abort(
    rig: Annotated[str | None, typer.Option("--rig", help=options.CLIENT_RIG_HELP)] = None,
    socket_path: Annotated[Path | None, typer.Option("--socket", help=options.SOCKET_HELP)] = None,
) -> None:
    """Abort the running move; waits until its outputs are zeroed and prints its summary.

    Exit 0 aborted; 2 nothing to abort (no move running) or no service.
    """
    from prctl.service.follow import follow_move

    with options.connect(rig, socket_path) as client:
        # the wrong rig's move is not aborted either
        options.check_served_rig(rig, str(client.call("status")["rig"]), client.path)
        run_dir = client.call("abort").get("run_dir")
        if run_dir is None:
            typer.echo("aborted before its first tick; nothing moved")
            return
        outcome = follow_move(client, str(run_dir), lambda _progress: None)
    for line in outcome["summary"]:
        typer.echo(line)
    typer.echo(run_dir)
