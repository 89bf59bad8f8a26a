"""A device script (the emulator's, the simulated AVR's) started as an operator starts it."""

from __future__ import annotations

import select
import subprocess
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path


@contextmanager
def pty_script(script: Path, args: list[str], err: Path, start_s: float) -> Iterator[str]:
    """Runs `script` until the block ends; its pty path. It must end cleanly on SIGTERM."""
    with err.open("w") as stderr:
        process = subprocess.Popen(
            [sys.executable, str(script), *args],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=stderr,
            text=True,
        )
        assert process.stdout is not None
        try:
            ready, _, _ = select.select([process.stdout], [], [], start_s)
            path = process.stdout.readline().strip() if ready else ""
            assert path.startswith("/dev/"), err.read_text()
            yield path
        finally:
            process.terminate()
            process.wait(timeout=20)
            process.stdout.close()
    assert process.returncode == 0, err.read_text()
