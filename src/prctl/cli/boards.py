"""`prctl boards`: the boards prctl can see, each with the URL that opens it (docs/design.md §9)."""

from __future__ import annotations

import json
from dataclasses import asdict
from typing import Annotated

import typer

from prctl.cli import options


def boards(
    rig: Annotated[
        str, typer.Option("--rig", help="check MCC devices against this rig; " + options.RIG_HELP)
    ] = "prototype",
    as_json: Annotated[bool, typer.Option("--json", help="print the list as JSON")] = False,
) -> None:
    """List the simulator, the MCC devices and the serial ports, with their board URLs."""
    from prctl.boards.registry import discover

    found = discover(options.rig(rig))
    if as_json:
        typer.echo(json.dumps([asdict(entry) for entry in found], indent=2))
        return
    width = max(len(entry.url or entry.kind) for entry in found)
    for entry in found:
        typer.echo(f"{entry.url or entry.kind:<{width}}  {entry.description}")
        if entry.problem:
            typer.echo(f"{'':<{width}}  ! {entry.problem}")
        elif entry.url is not None:
            typer.echo(f"{'':<{width}}  pacing: {_pacing(entry.cannot_pace)}")


def _pacing(cannot_pace: str | None) -> str:
    """Who can keep the time of a move on this board (`prctl run --pacing`)."""
    if cannot_pace is None:
        return "board or host (it can play the table on its own clock)"
    return f"host only ({cannot_pace})"
