"""Option parsing shared by the commands: quantities with units, rigs, one-line errors."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from prctl.config import RigConfig

RIG_HELP = "a shipped rig name (prototype, model) or a path to a rig TOML file"
LENGTH_HELP = "a length; a bare number is in inches, or give a unit (3.5mm)"
ANGLE_HELP = "an angle; a bare number is in radians, or give a unit (5deg)"
TIME_HELP = "a time; a bare number is in seconds, or give a unit (1500ms)"
SOCKET_HELP = "the service's socket (default /run/prctl/RIG.sock)"


def length(text: str, option: str) -> float:
    from prctl.units import cli_quantity

    return cli_quantity(text, bare_unit="in", si_unit="m", option=option)


def angle(text: str, option: str) -> float:
    from prctl.units import cli_quantity

    return cli_quantity(text, bare_unit="rad", si_unit="rad", option=option)


def duration(text: str, option: str) -> float:
    from prctl.units import cli_quantity

    return cli_quantity(text, bare_unit="s", si_unit="s", option=option)


def rig(name: str) -> RigConfig:
    from prctl.config import load_rig

    return load_rig(name)


def service_socket(rig: str, given: Path | None) -> Path:
    """The socket a client talks to: `--socket`, else the rig's under /run/prctl."""
    from prctl.service.client import rig_socket

    return given if given is not None else rig_socket(rig)


def rt_priority(value: int | None) -> int | None:
    """`--rt-priority`: a SCHED_FIFO priority the kernel accepts, or None."""
    from prctl.errors import ConfigError
    from prctl.runner.rt import check_priority

    if value is not None and (why := check_priority(value)) is not None:
        raise ConfigError(f"{value} is not a valid priority: {why}", key="--rt-priority")
    return value
