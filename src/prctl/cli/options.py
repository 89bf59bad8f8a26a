"""Option parsing shared by the commands: quantities with units, rigs, one-line errors."""

from __future__ import annotations

import errno
import os
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from prctl.boards.registry import BoardUrl
    from prctl.clock import Clock
    from prctl.config import RigConfig
    from prctl.errors import PrctlError
    from prctl.records.schema import Mode, Pacing
    from prctl.service.client import ServiceClient

RIG_HELP = "a shipped rig name (prototype, model) or a path to a rig TOML file"
LENGTH_HELP = "a length; a bare number is in inches, or give a unit (3.5mm)"
ANGLE_HELP = "an angle; a bare number is in radians, or give a unit (5deg)"
TIME_HELP = "a time; a bare number is in seconds, or give a unit (1500ms)"
SOCKET_HELP = "the service's socket (default /run/prctl/RIG.sock)"
CLIENT_RIG_HELP = (
    "the rig whose service to use (its name; with --socket, checked against the service's "
    "rig; without, the service's rig is used)"
)
X_HELP = "picture point x (with --y; without both, the rig's default move); " + LENGTH_HELP
Y_HELP = "picture point y (with --x; without both, the rig's default move); " + LENGTH_HELP


def length(text: str, option: str) -> float:
    from prctl.units import cli_quantity

    return cli_quantity(text, bare_unit="in", si_unit="m", option=option)


def angle(text: str, option: str) -> float:
    from prctl.units import cli_quantity

    return cli_quantity(text, bare_unit="rad", si_unit="rad", option=option)


def move_time(text: str) -> float:
    """`--move-time` in seconds, capped as the service's API caps it."""
    from prctl.config_bounds import MAX_MOVE_TIME_S
    from prctl.errors import ConfigError
    from prctl.units import cli_quantity

    seconds = cli_quantity(text, bare_unit="s", si_unit="s", option="--move-time")
    if not 0 < seconds <= MAX_MOVE_TIME_S:
        raise ConfigError(
            f"{text!r} is outside (0, {MAX_MOVE_TIME_S:g} s]; give a move time within it",
            key="--move-time",
        )
    return seconds


def rig(name: str) -> RigConfig:
    from prctl.config import load_rig

    return load_rig(name)


def run_clock(url: BoardUrl, virtual_time: bool, yes: bool, what: str) -> Clock:
    """The clock a run on `url` plays by, once `--virtual-time` and `--yes` are known to fit
    it: simulated time drives only a board that follows its clock (the simulator), and
    without a terminal nobody can answer the confirmation of `what` (a move, the experiment)."""
    import sys

    from prctl.boards.registry import capabilities, schemes_that
    from prctl.clock import MonotonicClock, VirtualClock
    from prctl.errors import ConfigError

    if virtual_time and not capabilities(url).follows_clock:
        instead = " or ".join(f"--board {s}://" for s in schemes_that(lambda c: c.follows_clock))
        raise ConfigError(
            f"simulated time drives only the simulator, not {url.scheme}://; drop "
            f"--virtual-time or use {instead}",
            key="--virtual-time",
        )
    if not yes and not sys.stdin.isatty():
        raise ConfigError(
            f"stdin is not a terminal, so {what} cannot be confirmed; pass --yes to start "
            "it without asking",
            key="--yes",
        )
    return VirtualClock() if virtual_time else MonotonicClock()


def board_url(given: str | None, config: RigConfig) -> BoardUrl:
    """`--board` (the rig's board when not given; an empty one is refused, not taken for
    it) with its options checked against the rig, short of opening the board, so that a
    bad URL is refused before anything (the start pose) is measured."""
    from prctl.boards.registry import check_board_url

    return check_board_url(config.board if given is None else given, config)


def mode(text: str) -> Mode:
    """`--mode`, in any case (`PID`)."""
    from prctl.errors import ConfigError
    from prctl.records.schema import MODES

    for known in MODES:
        if text.lower() == known:
            return known
    raise ConfigError(f"unknown mode {text!r}; choose {' or '.join(MODES)}", key="--mode")


def pacing(text: str, mode: Mode) -> Pacing:
    """`--pacing`, in any case; `board` with `--mode pid` refused (PID is host-paced)."""
    from prctl.errors import ConfigError
    from prctl.records.schema import PACINGS
    from prctl.runner.pacing import pid_refusal

    chosen = next((known for known in PACINGS if text.lower() == known), None)
    if chosen is None:
        raise ConfigError(f"unknown pacing {text!r}; choose {', '.join(PACINGS)}", key="--pacing")
    refused = pid_refusal(chosen, mode)
    if refused is not None:
        raise ConfigError(refused)
    return chosen


def connect(rig: str | None, socket: Path | None, timeout: float | None = None) -> ServiceClient:
    """A client of the service on `--socket`, else on the rig's socket under /run/prctl."""
    from prctl.errors import ConfigError
    from prctl.service.client import REPLY_TIMEOUT_S, ServiceClient, rig_socket

    if socket is None and rig is None:
        raise ConfigError(
            "give the rig whose service to use (--rig prototype), or its socket (--socket PATH)",
            key="--rig",
        )
    path = socket if socket is not None else rig_socket(str(rig))
    wait = REPLY_TIMEOUT_S if timeout is None else timeout
    return ServiceClient(path, wait, rig=rig, socket_given=socket is not None)


def check_served_rig(asked: str | None, served: str, path: Path) -> str:
    """The rig to use: the service's, which `--rig` (when given) must name.

    A client that moved the rig a socket belongs to, whatever `--rig` said, would move
    the wrong rig; a path to a rig's TOML is compared by its config's name.
    """
    from prctl.errors import ConfigError

    if asked is None:
        return served
    name = rig(asked).name if asked.endswith(".toml") or "/" in asked else asked
    if name != served:
        raise ConfigError(
            f"the service on {path} serves rig {served!r}, not {name!r}; nothing moved: give "
            f"--rig {served}, or the socket of {name}'s service",
            key="--rig",
        )
    return served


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

    @property
    def unit(self) -> str:
        """The length unit results are shown in: the one `x` was typed in (inches if bare)."""
        from prctl.units import typed_length_unit

        return typed_length_unit(self.x)

    def typed(self) -> str:
        """`x 3.5mm, y 3.5mm` as typed; a bare number is given its unit (`x 0.1378 in`)."""
        from prctl.units import parse_quantity

        def with_unit(text: str) -> str:
            return text if parse_quantity(text)[1] is not None else f"{text} in"

        return f"x {with_unit(self.x)}, y {with_unit(self.y)}"

    def describe(self) -> str:
        """The target as the confirmation and the summary name it: as typed, and in SI
        unless it was typed in millimetres."""
        where = "the rig's default move" if self.is_default else "as given"
        if self.unit != "mm":
            where = f"{self.x_m * 1e3:.3f} mm, {self.y_m * 1e3:.3f} mm; {where}"
        return f"target: picture point {self.typed()} ({where})"


def given_point(x: str | None, y: str | None) -> PicturePoint | None:
    """`--x` and `--y`; None when neither is given; one alone is refused."""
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
    return None


def picture_point(x: str | None, y: str | None, config: RigConfig | str) -> PicturePoint:
    """`--x` and `--y`, or the rig's default move when neither is given; one alone is refused.

    `config` may be a rig's name, loaded only for the default: a client of the service needs no
    config to pass on coordinates it was given.
    """
    from prctl.errors import ConfigError

    point = given_point(x, y)
    if point is not None:
        return point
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


#: the longest file name a Linux file system takes (NAME_MAX)
MAX_NAME_BYTES = 255
#: the longest path the kernel takes (PATH_MAX, its closing NUL included)
MAX_PATH_BYTES = 4096
#: errors writing an output that are the machine's fault (exit 1), not the path's (exit 2)
_FAULT_ERRNOS = frozenset({errno.ENOSPC, errno.EDQUOT, errno.EIO, errno.EFBIG})


def _check_path_text(text: str, option: str) -> Path:
    """Refuse a path no file system would take, before anything runs or is written; the
    text is checked, not a `Path`, which reads "" as the current directory."""
    from prctl.atomic import TEMPORARY_EXTRA_BYTES
    from prctl.errors import ConfigError
    from prctl.text import shown

    if text == "" or not text.isprintable():
        what = "empty" if text == "" else "holds a control character (a newline?)"
        raise ConfigError(f"the path {shown(text)} is {what}; give a file name", key=option)
    path = Path(text)
    for part in path.parts:
        if len(part.encode(errors="surrogateescape")) > MAX_NAME_BYTES:
            raise ConfigError(
                f"{shown(part)} is longer than a file name can be ({MAX_NAME_BYTES} bytes); "
                "give a shorter name",
                key=option,
            )
    # the writer's hidden file beside the path (prctl.atomic) must fit too
    longest = len(text.encode(errors="surrogateescape")) + TEMPORARY_EXTRA_BYTES
    if longest >= MAX_PATH_BYTES:
        raise ConfigError(
            f"the path {shown(text)} is longer than a path can be ({MAX_PATH_BYTES} bytes "
            "with the writer's temporary name); give a shorter path",
            key=option,
        )
    if not path.is_absolute():
        try:
            Path.cwd()
        except FileNotFoundError:
            raise ConfigError(
                f"the path {shown(text)} is relative to a working directory that was "
                "deleted; give an absolute path, or cd to a directory that exists",
                key=option,
            ) from None
    return path


def _check_parent(path: Path, option: str) -> None:
    """The nearest existing directory above `path` must be one we can create files in."""
    from prctl.errors import ConfigError

    parent = path.absolute().parent
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    if not parent.is_dir() or not os.access(parent, os.W_OK | os.X_OK):
        raise ConfigError(
            f"cannot write under {parent}: not a writable directory; give a path in one",
            key=option,
        )


def output_dir(text: str, option: str) -> Path:
    """An output directory, checked before any work is done: a sane path, a directory if
    it exists, else one that can be made."""
    from prctl.errors import ConfigError

    path = _check_path_text(text, option)
    if path.exists() and not path.is_dir():
        raise ConfigError(
            f"{path} exists and is not a directory; give a directory (new or existing)",
            key=option,
        )
    _check_parent(path, option)
    return path


def output_file(text: str, option: str, suffix: str) -> Path:
    """An output file ending in `suffix`, checked before any work is done; one that exists
    must be a regular file, since it is replaced (a device node or a fifo never is), and
    not a link (`prctl.atomic`)."""
    from prctl.atomic import refuse_link
    from prctl.errors import ConfigError

    path = _check_path_text(text, option)
    if path.suffix != suffix:
        raise ConfigError(f"{str(path)!r} is not a {suffix} file name", key=option)
    if path.exists() and not path.is_file():
        raise ConfigError(
            f"{path} exists and is not a regular file; give a new file or a {suffix} file "
            "to replace",
            key=option,
        )
    refuse_link(path)
    _check_parent(path, option)
    return path


def runs_dir(text: str, rig_name: str) -> Path:
    """`--runs-dir`, refused before the board is opened if a move could not record into it."""
    from prctl.records.writer import check_runs_dir

    path = _check_path_text(text, "--runs-dir")
    check_runs_dir(path, rig_name)
    return path


def write_error(exc: OSError, path: Path, option: str) -> PrctlError:
    """What writing an output failed on, as one line: a full disk or an I/O error is a fault
    (exit 1); a path the system refuses (/proc, a read-only mount) is bad input (exit 2)."""
    from prctl.errors import ConfigError, RecordError

    why = exc.strerror or str(exc)
    if exc.filename is not None:
        path = Path(str(exc.filename))
    if exc.errno in _FAULT_ERRNOS:
        return RecordError(f"cannot write {path}: {why}; free space or fix the disk, then retry")
    return ConfigError(f"cannot write {path}: {why}; give a writable path", key=option)
