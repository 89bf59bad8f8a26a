"""`prctl move`: one move through the running service, followed like `prctl run`."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import typer

from prctl.cli import options


def move(
    rig: Annotated[
        str,
        typer.Option(
            "--rig",
            help="the rig whose service to use (its name; its config gives the default move)",
        ),
    ],
    x: Annotated[str | None, typer.Option("--x", help=options.X_HELP)] = None,
    y: Annotated[str | None, typer.Option("--y", help=options.Y_HELP)] = None,
    mode: Annotated[
        str, typer.Option("--mode", help="feedforward (the thesis's open loop) or pid")
    ] = "feedforward",
    move_time: Annotated[
        str | None,
        typer.Option("--move-time", help="move time (default the rig's); " + options.TIME_HELP),
    ] = None,
    socket_path: Annotated[Path | None, typer.Option("--socket", help=options.SOCKET_HELP)] = None,
) -> None:
    """Move the rig through `prctl serve`, with the live view of `prctl run`.

    Exit 0 done; 1 aborted or failed (outputs zeroed, record saved); 2 refused before
    anything moved (bad input, unreachable, busy) or no service; 130 Ctrl-C (the move is
    aborted first).
    """
    from prctl.records.schema import RunStatus
    from prctl.runner import AbortRequest, abort_on_signals
    from prctl.runner.view import LiveView
    from prctl.service.client import ServiceClient
    from prctl.service.follow import follow_move

    point = options.picture_point(x, y, rig)
    if move_time is not None:
        # refused here as the service would, before connecting
        options.move_time(move_time)
    abort = AbortRequest()
    path = options.service_socket(rig, socket_path)
    # From the request on, Ctrl-C and SIGTERM ask the service to abort the move.
    with ServiceClient(path) as client, abort_on_signals(abort):
        # The rig's default is sent as x and y, so the service's API has no default of its own.
        reply = client.call("move", x=point.x, y=point.y, mode=mode, move_time=move_time)
        run_dir = str(reply["run_dir"])
        typer.echo(point.describe())
        typer.echo(f"moving: {run_dir}")
        with LiveView(sys.stdout, interactive=sys.stdout.isatty()) as view:
            outcome = follow_move(client, run_dir, view.update, abort)
    typer.echo(point.describe())
    for line in outcome["summary"]:
        typer.echo(line)
    typer.echo(run_dir)
    interrupted = abort.is_set() and outcome["status"] != RunStatus.COMPLETED
    raise typer.Exit(abort.exit_code if interrupted else int(outcome["exit_code"]))
