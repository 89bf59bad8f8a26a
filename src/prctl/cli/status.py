"""`prctl status`: what the service is doing, and how its last move ended."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Any

import typer

from prctl.cli import options


def status(
    rig: Annotated[str | None, typer.Option("--rig", help=options.CLIENT_RIG_HELP)] = None,
    socket_path: Annotated[Path | None, typer.Option("--socket", help=options.SOCKET_HELP)] = None,
    as_json: Annotated[bool, typer.Option("--json", help="the service's reply as JSON")] = False,
) -> None:
    """Show the service's state: idle, or the running move's progress; the last outcome."""
    with options.connect(rig, socket_path, timeout=5.0) as client:
        reply = client.call("status")
        options.check_served_rig(rig, str(reply["rig"]), client.path)
    if as_json:
        typer.echo(json.dumps(reply, indent=2))
        return
    for line in status_lines(reply):
        typer.echo(line)


def status_lines(reply: dict[str, Any]) -> list[str]:
    head = f"{reply['rig']} (board {reply['board']}): {reply['state']}"
    if reply.get("stopping"):
        head += ", stopping"
    lines = [head]
    if reply.get("board_error"):
        lines.append(f"board error: {reply['board_error']}")
    inputs = reply.get("inputs")
    if inputs is not None:
        ai = inputs["ai_v"]
        lines.append(
            f"rig at theta {inputs['theta_rad']:+.5f} rad, xoa {inputs['xoa_m']:.5f} m; "
            f"D/A loop-back {ai[0]:+.3f} {ai[2]:+.3f} V"
        )
    move = reply.get("move")
    if move is not None:
        lines.append(f"move to {move['label']} ({move['mode']}): {move['run_dir'] or '...'}")
        progress = move.get("progress")
        if progress is None or progress["stage"] in ("start", "planned"):
            lines.append("measuring the start pose and planning")
        else:
            from prctl.runner.progress import progress_from_fields
            from prctl.runner.view import progress_line

            lines.append(progress_line(progress_from_fields(progress)))
    last = reply.get("last")
    if last is None:
        lines.append("no move since the service started")
    else:
        lines.append(f"last move: {last['summary'][0]} ({last['dir']})")
        lines.extend(f"  {line}" for line in last["summary"][1:])
    return lines
