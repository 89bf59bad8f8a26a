"""Reading only regular files, and only so much of them.

A path in a shared runs directory or a site's config directory may name anything: a FIFO
(opening it waits for a writer that never comes), a device (`/dev/zero` never ends, opening
a serial port resets the board on it), a directory, or a link to one of these. A reader
looks at what the path is before opening it, opens without waiting, checks that the
descriptor is the regular file it looked at, and reads no more than its cap.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

from prctl.errors import PrctlError

_KINDS = (
    (stat.S_ISDIR, "a directory"),
    (stat.S_ISFIFO, "a FIFO"),
    (stat.S_ISSOCK, "a socket"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISLNK, "a symbolic link"),
)
_OPEN = os.O_RDONLY | os.O_NONBLOCK | os.O_NOCTTY | os.O_CLOEXEC
_CHUNK = 1 << 20


class UnreadableFileError(PrctlError, ValueError):
    """A file that is not a regular one, or is larger than its reader takes."""


class FileTooLargeError(UnreadableFileError):
    """A regular file larger than its reader's cap."""

    def __init__(self, limit: int) -> None:
        self.limit = limit
        super().__init__(f"is larger than {limit} bytes")


def file_kind(mode: int) -> str:
    """`a FIFO`, `a directory`, ... for a `st_mode`; `a regular file` for one."""
    return next((kind for test, kind in _KINDS if test(mode)), "a regular file")


def read_regular(path: Path, limit: int) -> bytes:
    """`path`'s bytes if it is a regular file (or a link to one) of at most `limit` bytes.

    `UnreadableFileError` says why not; `OSError` is the system's (missing, no permission).
    """
    seen = path.stat()
    _require_regular(seen)
    fd = os.open(path, _OPEN)
    try:
        opened = os.fstat(fd)
        _require_regular(opened)
        if (opened.st_dev, opened.st_ino) != (seen.st_dev, seen.st_ino):
            raise UnreadableFileError("was replaced while it was opened")
        if opened.st_size > limit:
            raise FileTooLargeError(limit)
        chunks: list[bytes] = []
        total = 0
        while total <= limit:  # a file growing while it is read stops at the cap too
            chunk = os.read(fd, min(_CHUNK, limit + 1 - total))
            if not chunk:
                break
            chunks.append(chunk)
            total += len(chunk)
    finally:
        os.close(fd)
    if total > limit:
        raise FileTooLargeError(limit)
    return b"".join(chunks)


def _require_regular(info: os.stat_result) -> None:
    if not stat.S_ISREG(info.st_mode):
        raise UnreadableFileError(f"is {file_kind(info.st_mode)}, not a regular file")
