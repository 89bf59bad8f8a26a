"""`prctl check-config`: validate a rig config and print its derived motor constants."""

from __future__ import annotations

import json
from typing import Annotated

import typer

from prctl.cli import options


def check_config(
    rig: Annotated[str, typer.Argument(help=options.RIG_HELP)],
    as_json: Annotated[
        bool, typer.Option("--json", help="print the derived constants as JSON")
    ] = False,
    plant: Annotated[
        str | None,
        typer.Option("--plant", help="overlay a plant file (configs/plants/ name or path) first"),
    ] = None,
) -> None:
    """Validate a rig config and print the derived constants (tau_m, tau_e, KD, currents)."""
    from prctl.config import with_plant
    from prctl.plan.derived import derive

    config = options.rig(rig)
    # refused as `run` would, short of opening the board
    options.board_url(config.board, config)
    if plant is not None:
        config = with_plant(config, plant)
    axes = {name: derive(getattr(config, name).motor) for name in ("theta", "xoa")}
    if as_json:
        doc = {
            "rig": config.name,
            "source": config.source,
            "axes": {name: d.as_dict() for name, d in axes.items()},
        }
        typer.echo(json.dumps(doc, indent=2))
        return
    from prctl.cli.config_view import show_config

    show_config(config, axes)
