"""Run `prctl` as a user does: a subprocess, its exit code, stdout and stderr."""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Mapping
from pathlib import Path


def prctl(
    *args: str | Path, timeout: float = 120, env: Mapping[str, str] | None = None
) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "prctl", *map(str, args)],
        capture_output=True,
        text=True,
        timeout=timeout,
        stdin=subprocess.DEVNULL,
        env=env,
    )


def rig_with_board(directory: Path, url: str) -> Path:
    """A copy of the prototype rig's config in `directory` whose default board is `url`."""
    from prctl.config_files import shipped_dir

    text = (shipped_dir() / "prototype.toml").read_text()
    path = directory / "bench.toml"
    path.write_text(text.replace('board = "sim://"', f'board = "{url}"', 1))
    assert path.read_text() != text
    return path


def one_error_line(result: subprocess.CompletedProcess[str]) -> str:
    """The single `error: ...` line a user error prints, with no traceback."""
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("error: "), result.stderr
    return lines[0]
