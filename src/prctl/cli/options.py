"""Option parsing shared by the commands: quantities with units, rigs, one-line errors."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from prctl.config import RigConfig

RIG_HELP = "a shipped rig name (prototype, model) or a path to a rig TOML file"
LENGTH_HELP = "a length; a bare number is in inches, or give a unit (3.5mm)"
ANGLE_HELP = "an angle; a bare number is in radians, or give a unit (5deg)"
TIME_HELP = "a time; a bare number is in seconds, or give a unit (1500ms)"
SOCKET_HELP = "the service's socket (default /run/prctl/RIG.sock)"
X_HELP = "picture point x (with --y; without both, the rig's default move); " + LENGTH_HELP
Y_HELP = "picture point y (with --x; without both, the rig's default move); " + LENGTH_HELP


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


RT_PRIORITY_HELP = "SCHED_FIFO priority for the loop (default 40), with mlockall"
NO_RT_HELP = "run the loop at normal priority, without asking for SCHED_FIFO and mlockall"


def rt_priority(
    value: int | None, no_rt: bool = False, *, virtual_time: bool = False
) -> int | None:
    """`--rt-priority`/`--no-rt`: the SCHED_FIFO priority to ask for, or None for none.

    Real time is asked for by default, since a refusal costs nothing (the record and the
    summary say what was obtained); simulated time has no deadlines, so it asks only
    when told to.
    """
    from prctl.errors import ConfigError
    from prctl.runner.rt import DEFAULT_PRIORITY, check_priority

    if no_rt:
        if value is not None:
            raise ConfigError(
                "--no-rt and --rt-priority contradict each other; give one of them",
                key="--no-rt",
            )
        return None
    if value is None:
        return None if virtual_time else DEFAULT_PRIORITY
    if (why := check_priority(value)) is not None:
        raise ConfigError(f"{value} is not a valid priority: {why}", key="--rt-priority")
    return value


@dataclass(frozen=True)
class PicturePoint:
    """Where a move goes: `--x`/`--y` as typed, or the rig config's `[move]`."""

    x: str
    y: str
    x_m: float
    y_m: float
    is_default: bool

    def describe(self) -> str:
        """The target as the confirmation and the summary name it."""
        where = "the rig's default move" if self.is_default else "as given"
        return f"target: picture point x {self.x}, y {self.y} ({where})"


def picture_point(x: str | None, y: str | None, config: RigConfig | str) -> PicturePoint:
    """`--x` and `--y`, or the rig's default move when neither is given; one alone is refused.

    `config` may be a rig's name, loaded only for the default: a client of the service needs no
    config to pass on coordinates it was given.
    """
    from prctl.errors import ConfigError

    if x is not None and y is not None:
        return PicturePoint(x, y, length(x, "--x"), length(y, "--y"), is_default=False)
    if x is not None or y is not None:
        given, missing = ("--x", "--y") if x is not None else ("--y", "--x")
        raise ConfigError(
            f"missing while {given} is given; give both, or neither for the rig's default "
            "move ([move] in its config)",
            key=missing,
        )
    if isinstance(config, str):
        config = rig(config)
    if config.move is None:
        raise ConfigError(
            f"rig {config.name!r} names no default move; give --x and --y, or add a [move] "
            f'table with x and y to {config.source} (x = "3.5 mm")',
            key="--x",
        )
    raw = config.raw["move"]
    return PicturePoint(str(raw["x"]), str(raw["y"]), config.move.x, config.move.y, is_default=True)
