"""`prctl move`: one move through the running service, followed like `prctl run`."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import typer

from prctl.cli import moving, options


def move(
    rig: Annotated[str | None, typer.Option("--rig", help=options.CLIENT_RIG_HELP)] = None,
    x: Annotated[str | None, typer.Option("--x", help=options.X_HELP)] = None,
    y: Annotated[str | None, typer.Option("--y", help=options.Y_HELP)] = None,
    mode: Annotated[
        str, typer.Option("--mode", help="feedforward (the thesis's open loop) or pid")
    ] = "feedforward",
    pacing: moving.PacingOption = "auto",
    move_time: Annotated[
        str | None,
        typer.Option("--move-time", help="move time (default the rig's); " + options.TIME_HELP),
    ] = None,
    socket_path: Annotated[Path | None, typer.Option("--socket", help=options.SOCKET_HELP)] = None,
) -> None:
    """Move the rig through `prctl serve`, with the live view of `prctl run`.

    Exit 0 done; 1 aborted or failed (outputs zeroed, record saved); 2 refused before
    anything moved (bad input, the wrong rig's service, unreachable, busy) or no service;
    130 Ctrl-C (the move is aborted first).
    """
    from prctl.cli.terminal import no_echo
    from prctl.records.schema import RunStatus
    from prctl.runner import AbortRequest, abort_on_signals
    from prctl.runner.view import LiveView
    from prctl.service.follow import follow_move

    given = options.given_point(x, y)
    chosen_mode = options.mode(mode)
    chosen_pacing = options.pacing(pacing, chosen_mode)
    if move_time is not None:
        # refused here as the service would, before connecting
        options.move_time(move_time)
    abort = AbortRequest()
    with options.connect(rig, socket_path) as client:
        status = client.call("status")
        options.check_served_rig(rig, str(status["rig"]), client.path)
        # The rig's default is sent as x and y, so the service's API has no default of its own;
        # it is read from the rig's config by the same search, or from the service's file.
        point = given or options.picture_point(None, None, rig or str(status["rig_source"]))
        # From the request on, Ctrl-C and SIGTERM ask the service to abort the move.
        with abort_on_signals(abort):
            reply = client.call(
                "move",
                x=point.x,
                y=point.y,
                mode=chosen_mode,
                move_time=move_time,
                pacing=chosen_pacing,
            )
            run_dir = str(reply["run_dir"])
            _show_plan(run_dir, point)
            with no_echo(sys.stdin), LiveView(sys.stdout, interactive=sys.stdout.isatty()) as view:
                outcome = follow_move(client, run_dir, view.update, abort)
    typer.echo(point.describe())
    for line in outcome["summary"]:
        typer.echo(line)
    typer.echo(run_dir)
    interrupted = abort.is_set() and outcome["status"] != RunStatus.COMPLETED
    raise typer.Exit(abort.exit_code if interrupted else int(outcome["exit_code"]))


def _show_plan(run_dir: str, point: options.PicturePoint) -> None:
    """What `prctl run` shows before its move: the board, the target, start and plan.

    The service writes them into the run's `meta.json` before its first tick; a client
    that may not read the record (another user's runs directory) shows the target alone.
    """
    from prctl.records.listing import read_meta
    from prctl.records.summary import board_kind, plan_lines

    meta = read_meta(Path(run_dir))
    if meta is not None:
        typer.echo(f"board: {meta['board']} ({board_kind(meta['board'])})")
    typer.echo(point.describe())
    if meta is not None:
        for line in plan_lines(meta["start"], meta["planned"], meta["mode"], point.unit):
            typer.echo(line)
    typer.echo(f"moving: {run_dir}")
