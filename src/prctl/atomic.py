"""Output files written whole or not at all, and on the disk once written.

A full disk or a failing write must leave the file that was there (or none), never half
of one that a later reader takes for whole: the new content goes to a hidden file beside
the target, renamed over it only once written, and removed if the write fails. The file
is fsynced before the rename and its directory after it, so that a power cut cannot
leave the new name on an empty file (or the old file back) either: a run record's
`meta.json` and everything else written this way take the same path to the disk.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path


def fsync_dir(directory: Path) -> None:
    """Make a rename (or a new name) in `directory` durable."""
    fd = os.open(directory, os.O_RDONLY | os.O_DIRECTORY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _fsync_file(path: Path) -> None:
    # Any descriptor of the file flushes its data: the writer's own may be gone already
    # (`write` is given a path, e.g. for matplotlib's savefig).
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def write_atomic(path: Path, write: Callable[[Path], object]) -> Path:
    """`write(partial)`, then `partial` fsynced and renamed to `path`; `path` is returned."""
    path.parent.mkdir(parents=True, exist_ok=True)
    partial = path.with_name(f".{path.name}.partial")
    try:
        write(partial)
        _fsync_file(partial)
        partial.replace(path)
    except OSError:
        partial.unlink(missing_ok=True)
        raise
    fsync_dir(path.parent)
    return path


def write_bytes_atomic(path: Path, data: bytes) -> Path:
    """`data` as `path`, whole or not at all."""
    return write_atomic(path, lambda partial: partial.write_bytes(data))


def write_text_atomic(path: Path, text: str) -> Path:
    """`text` (UTF-8) as `path`, whole or not at all."""
    return write_bytes_atomic(path, text.encode("utf-8"))
