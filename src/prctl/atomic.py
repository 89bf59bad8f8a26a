"""Output files written whole or not at all.

A full disk or a failing write must leave the file that was there (or none), never half
of one that a later reader takes for whole: the new content goes to a hidden file beside
the target, renamed over it only once written, and removed if the write fails.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path


def write_atomic(path: Path, write: Callable[[Path], object]) -> Path:
    """`write(partial)` then `partial` renamed to `path`; `path` is returned."""
    path.parent.mkdir(parents=True, exist_ok=True)
    partial = path.with_name(f".{path.name}.partial")
    try:
        write(partial)
        partial.replace(path)
    except OSError:
        partial.unlink(missing_ok=True)
        raise
    return path


def write_text_atomic(path: Path, text: str) -> Path:
    """`text` (UTF-8) as `path`, whole or not at all."""
    return write_atomic(path, lambda partial: partial.write_text(text, encoding="utf-8"))
