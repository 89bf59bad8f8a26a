"""`prctl check-config`: validate a rig config and print its derived motor constants."""

from __future__ import annotations

import json
from typing import TYPE_CHECKING, Annotated

import typer

from prctl.cli import options

if TYPE_CHECKING:
    from prctl.config import RigConfig


def _check_board(config: RigConfig) -> None:
    """Refuse the rig's board URL as `run` would, short of opening the board."""
    from prctl.boards.registry import parse_board_url
    from prctl.boards.serial.options import parse_serial_options
    from prctl.boards.sim.options import parse_sim_options

    url = parse_board_url(config.board)
    if url.scheme == "sim":
        parse_sim_options(url, config)
    elif url.scheme == "serial":
        parse_serial_options(url, config)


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
    _check_board(config)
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
