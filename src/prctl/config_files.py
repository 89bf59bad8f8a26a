"""Where a rig's TOML file is, and reading it without trusting it.

A rig name resolves through an explicit path, `$PRCTL_CONFIG_DIR`, `/etc/prctl`, then the
configs shipped inside the package; a file is read only within size, line and nesting caps,
since tomllib's cost grows with depth faster than the file.
"""

from __future__ import annotations

import errno
import os
import stat
import tomllib
from importlib import resources
from pathlib import Path
from typing import Any

from prctl.errors import ConfigError
from prctl.regular_file import FileTooLargeError, UnreadableFileError, file_kind, read_regular
from prctl.text import shown

ETC_DIR = Path("/etc/prctl")
#: tables and arrays nested deeper than this are refused (the shipped configs use 3)
MAX_NESTING = 8
#: a config file larger than this is refused unread (the shipped ones are under 5 KiB)
MAX_CONFIG_BYTES = 64 * 1024
#: tomllib's dotted keys cost the square of their depth (`[a.a.a…]`, 30 000 deep, takes
#: seconds): a line is capped before tomllib sees it
MAX_LINE = 1024


def shipped_dir() -> Path:
    return Path(str(resources.files("prctl") / "configs"))


def _search_dirs() -> list[Path]:
    dirs = []
    env = os.environ.get("PRCTL_CONFIG_DIR")
    if env:
        dirs.append(Path(env))
    dirs += [ETC_DIR, shipped_dir()]
    return dirs


def _is_path(name: str) -> bool:
    return name.endswith(".toml") or os.sep in name or name.startswith(".")


def _is_file(path: Path) -> bool:
    """Whether `path` is a file; a name no file system takes (too long) is none.

    Something else there (a link whose mount is gone, a directory, a FIFO, a file behind
    a directory we may not search) is refused rather than passed over: a site's config
    that vanished must not quietly give way to the next one in the search path.
    """
    try:
        info = path.lstat()
    except (FileNotFoundError, NotADirectoryError):
        return False
    except OSError as exc:
        if exc.errno == errno.ENAMETOOLONG:
            return False
        raise _unusable(path, f"cannot be looked at ({exc.strerror})") from None
    if stat.S_ISLNK(info.st_mode):
        try:
            info = path.stat()
        except OSError as exc:
            raise _unusable(path, f"is a symbolic link to nothing ({exc.strerror})") from None
    if not stat.S_ISREG(info.st_mode):
        raise _unusable(path, f"is {file_kind(info.st_mode)}, not a file")
    return True


def _unusable(path: Path, what: str) -> ConfigError:
    return ConfigError(
        f"{what}; restore the config file there or remove what is in its place",
        source=str(path),
    )


def resolve_rig(name: str) -> Path:
    """The file a rig name or path stands for."""
    if _is_path(name):
        path = Path(name)
        if not _is_file(path):
            raise ConfigError(f"no such rig config file {shown(name)}")
        return path
    for directory in _search_dirs():
        path = directory / f"{name}.toml"
        if _is_file(path):
            return path
    where = ", ".join(str(d) for d in _search_dirs())
    known = sorted(p.stem for p in shipped_dir().glob("*.toml"))
    raise ConfigError(
        f"unknown rig {shown(name)}: no such NAME.toml in {where}; shipped rigs: {', '.join(known)}"
    )


def resolve_plant(name: str) -> Path:
    """A plant overlay: a path, or the name of a file in the shipped `plants/`."""
    path = Path(name) if _is_path(name) else shipped_dir() / "plants" / f"{name}.toml"
    if not _is_file(path):
        known = sorted(p.stem for p in (shipped_dir() / "plants").glob("*.toml"))
        raise ConfigError(
            f"no such plant overlay {shown(name)}; shipped overlays: {', '.join(known)}"
        )
    return path


def read_toml(path: Path) -> dict[str, Any]:
    """A config file's TOML, refused in one line if too large, malformed or too deep."""
    try:
        text = read_regular(path, MAX_CONFIG_BYTES)
    except OSError as exc:
        raise ConfigError(f"cannot read: {exc.strerror}", source=str(path)) from None
    except FileTooLargeError:
        raise ConfigError(
            f"larger than {MAX_CONFIG_BYTES // 1024} KiB; a rig config is a few KiB",
            source=str(path),
        ) from None
    except UnreadableFileError as exc:
        raise ConfigError(str(exc), source=str(path)) from None
    longest = max(len(line) for line in text.splitlines() or [b""])
    if longest > MAX_LINE:
        raise ConfigError(
            f"a line of {longest} characters; lines are at most {MAX_LINE}", source=str(path)
        )
    too_deep = ConfigError(
        f"tables or arrays nested deeper than {MAX_NESTING} levels", source=str(path)
    )
    try:
        data = tomllib.loads(text.decode())
    except UnicodeDecodeError:
        raise ConfigError("not UTF-8 text", source=str(path)) from None
    except RecursionError:
        # tomllib recurses per level: a few hundred levels exhaust the stack
        raise too_deep from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"not valid TOML: {exc}", source=str(path)) from None
    if _depth(data) > MAX_NESTING:
        raise too_deep
    return data


def _depth(data: object) -> int:
    """How deeply `data`'s tables and arrays nest, walked without recursion."""
    deepest = 0
    stack: list[tuple[object, int]] = [(data, 1)]
    while stack:
        value, depth = stack.pop()
        if isinstance(value, dict):
            value = list(value.values())
        if isinstance(value, list):
            deepest = max(deepest, depth)
            stack.extend((child, depth + 1) for child in value)
    return deepest
