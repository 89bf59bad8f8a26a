"""The commands that move the rig take the board and real-time options alike: one name,
one default and one help each, the help naming the priority the loop asks for."""

from __future__ import annotations

import typer

from prctl.cli.app import app
from prctl.runner.rt import DEFAULT_PRIORITY

SHARED = ("--board", "--rt-priority", "--no-rt")
MOVING = ("run", "identify", "serve")


def _options(command: str) -> dict[str, tuple[object, str | None]]:
    group = typer.main.get_group(app)
    params = group.commands[command].params
    return {
        name: (param.default, getattr(param, "help", None))
        for param in params
        for name in param.opts
        if name in SHARED
    }


def test_run_identify_and_serve_share_the_board_and_real_time_options() -> None:
    declared = {command: _options(command) for command in MOVING}
    assert set(declared["run"]) == set(SHARED)
    assert declared["identify"] == declared["run"]
    assert declared["serve"] == declared["run"]


def test_the_priority_help_names_the_default_priority() -> None:
    _, help_text = _options("run")["--rt-priority"]
    assert f"(default {DEFAULT_PRIORITY})" in str(help_text)
