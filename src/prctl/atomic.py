"""Output files written whole or not at all, and never through a link someone else planted.

A full disk or a failing write must leave the file that was there (or none), never half
of one that a later reader takes for whole: the new content goes to a hidden file beside
the target, fsynced, renamed over it only once written, and removed if the write fails.

The directories may be shared by the operators' group (systemd/README.md), where another
user can plant any name: the hidden file gets a new random name and is created
exclusively (`O_CREAT | O_EXCL | O_NOFOLLOW`: it fails rather than open what is there),
and is written through the descriptor that made it, never reopened by name. A target
that is a symbolic link is refused: prctl makes none, so it is not the writer's.
"""

from __future__ import annotations

import os
import secrets
import stat
from collections.abc import Callable
from pathlib import Path
from typing import BinaryIO

from prctl.errors import ConfigError

#: mode of a new file before the umask (the group reads the shared run directories)
FILE_MODE = 0o666
_CREATE = os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW | os.O_CLOEXEC
_ATTEMPTS = 100
#: what the hidden name adds to the target's: `.`, `.XXXXXXXX.partial`
TEMPORARY_EXTRA_BYTES = 18
#: the longest name a Linux file system takes (NAME_MAX)
_NAME_MAX = 255


def refuse_link(path: Path) -> None:
    """`ConfigError` (one line) if `path` is a symbolic link: a planted one, prctl makes none."""
    try:
        is_link = stat.S_ISLNK(path.lstat().st_mode)
    except OSError:
        return  # not there (or not reachable): creating the file will say why
    if is_link:
        raise ConfigError(
            "is a symbolic link; prctl writes no file through one: remove it or give another path",
            source=str(path),
        )


def create_exclusive(path: Path, mode: int = FILE_MODE) -> tuple[int, Path]:
    """A new empty hidden file beside `path` (its descriptor, its name), made by us alone."""
    path.parent.mkdir(parents=True, exist_ok=True)
    for _ in range(_ATTEMPTS):
        partial = path.with_name(f".{_cut(path.name)}.{secrets.token_hex(4)}.partial")
        try:
            return os.open(partial, _CREATE, mode), partial
        except FileExistsError:
            continue
    raise FileExistsError(f"no free temporary name beside {path}")


def _cut(name: str) -> str:
    """`name` short enough that its hidden temporary name is still a file name."""
    room = _NAME_MAX - TEMPORARY_EXTRA_BYTES
    data = os.fsencode(name)
    return name if len(data) <= room else os.fsdecode(data[:room])


def commit(fd: int, partial: Path, path: Path) -> None:
    """The written file `fd` (named `partial`) fsynced and renamed over `path`.

    The name is checked to be still our file just before the rename: in a directory
    others may write, `partial` could have been swapped for something else.
    """
    os.fsync(fd)
    ours = os.fstat(fd)
    now = partial.lstat()
    if (now.st_dev, now.st_ino) != (ours.st_dev, ours.st_ino):
        raise FileExistsError(f"{partial} was replaced while it was written; nothing written")
    partial.replace(path)  # a rename replaces a link at `path`, never writes through it
    fsync_dir(path.parent)


def write_atomic(path: Path, write: Callable[[BinaryIO], object], mode: int = FILE_MODE) -> Path:
    """`write(file)` into a new hidden file, then it renamed to `path`; `path` is returned."""
    refuse_link(path)
    fd, partial = create_exclusive(path, mode)
    try:
        try:
            with os.fdopen(os.dup(fd), "wb") as fh:
                write(fh)
            commit(fd, partial, path)
        finally:
            os.close(fd)
    except BaseException:
        partial.unlink(missing_ok=True)
        raise
    return path


def write_bytes_atomic(path: Path, data: bytes) -> Path:
    """`data` as `path`, whole or not at all."""
    return write_atomic(path, lambda fh: fh.write(data))


def write_text_atomic(path: Path, text: str) -> Path:
    """`text` (UTF-8) as `path`, whole or not at all."""
    return write_bytes_atomic(path, text.encode("utf-8"))


def fsync_dir(directory: Path) -> None:
    """Make a rename (or a new name) in `directory` durable."""
    fd = os.open(directory, os.O_RDONLY | os.O_DIRECTORY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)
