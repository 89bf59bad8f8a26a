"""Reading only regular files: what a path that is not one is, in words for an error line."""

from __future__ import annotations

import stat

_KINDS = (
    (stat.S_ISDIR, "a directory"),
    (stat.S_ISFIFO, "a FIFO"),
    (stat.S_ISSOCK, "a socket"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISLNK, "a symbolic link"),
)


def file_kind(mode: int) -> str:
    """`a FIFO`, `a directory`, ... for a `st_mode`; `a regular file` for one."""
    return next((kind for test, kind in _KINDS if test(mode)), "a regular file")
