"""Running `prctl run` on the simulator as an operator does, and reading its record back."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from prctl.config_files import shipped_dir
from tests.unit.cli import prctl

INCH = 0.0254
RUN = (sys.executable, "-m", "prctl", "run")
THESIS_POINT = ("--x", "0.1378", "--y", "0.1378")
#: `prctl run` of the thesis's prototype set point, for the tests that start it themselves
PROTOTYPE_MOVE: tuple[str, ...] = (*RUN, "--rig", "prototype", *THESIS_POINT)
#: the signals issue 12 names as ways out of a move, written here as the contract, not
#: imported from the code that handles them
STOP_SIGNALS = (
    signal.SIGINT,
    signal.SIGTERM,
    signal.SIGHUP,
    signal.SIGQUIT,
    signal.SIGUSR1,
    signal.SIGUSR2,
    signal.SIGALRM,
    signal.SIGPIPE,
)
#: the prototype's changes that let a real-time move ride out any stall of a loaded test
#: machine (a shared VM's can exceed the 50 ms max_gap), for the tests whose subject is
#: not the loop's timing: that is tests/unit/test_runner_loop.py's, on an injected clock
PATIENT = {
    'max_gap = "50 ms"': 'max_gap = "10 s"',
    "max_overruns_in_row = 3\n": "max_overruns_in_row = 1000\n",
}
#: a move in real time (virtual time runs the longest, 60 s, in well under a second, too
#: close to a signal's delivery on a loaded machine), 10 s so that a signal sent once it
#: runs arrives mid-move; SCHED_FIFO where permitted, and a PATIENT rig
LONG_MOVE = ("--move-time", "10", "--rt-priority", "10")
#: a move in real time of 3 s, for what must happen while a move runs but not at a
#: given moment of it: a view's frames, keys typed, a stream that closes
SHORT_MOVE = ("--move-time", "3", "--rt-priority", "10")
#: a picture point whose 10 s table stays above break-away: the thesis point's, that slow,
#: leaves both shafts stuck and trips the frozen-pot check at 2.7 s
LONG_POINT = ("--x", "0.3", "--y", "0.3")


def prototype_variant(path: Path, changes: Mapping[str, str]) -> Path:
    """The shipped prototype rig with each `old: new` text change made, written to `path`."""
    text = (shipped_dir() / "prototype.toml").read_text()
    for old, new in changes.items():
        assert old in text, old
        text = text.replace(old, new)
    path.write_text(text)
    return path


def run_cli(
    runs: Path, *args: str, rig: str = "prototype", x: str = "0.1378", y: str = "0.1378"
) -> tuple[subprocess.CompletedProcess[str], Path | None]:
    """`prctl run ... --yes --runs-dir RUNS`; the run directory it printed last, if any."""
    result = prctl("run", "--rig", rig, "--x", x, "--y", y, "--yes", "--runs-dir", runs, *args)
    lines = result.stdout.strip().splitlines()
    run_dir = Path(lines[-1]) if lines and Path(lines[-1]).is_dir() else None
    return result, run_dir


def meta(run_dir: Path) -> dict[str, Any]:
    doc: dict[str, Any] = json.loads((run_dir / "meta.json").read_text())
    return doc


def samples(run_dir: Path) -> dict[str, NDArray[Any]]:
    """samples.csv by column; every line must have the header's number of fields."""
    lines = (run_dir / "samples.csv").read_text().splitlines()
    header = lines[0].split(",")
    rows = [line.split(",") for line in lines[1:]]
    assert all(len(row) == len(header) for row in rows)
    return {
        name: np.array([row[i] for row in rows], dtype=str if name == "phase" else float)
        for i, name in enumerate(header)
    }


class LiveRun:
    """`prctl run` in real time as a child process, to signal or kill mid-move."""

    def __init__(
        self,
        runs: Path,
        *args: str,
        rig: str = "prototype",
        point: tuple[str, ...] = THESIS_POINT,
    ) -> None:
        self.runs = runs
        self.process = subprocess.Popen(
            [
                *RUN,
                "--rig",
                rig,
                *point,
                "--yes",
                "--runs-dir",
                str(runs),
                *args,
            ],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )

    def wait_for_loop(self, timeout: float = 30.0) -> Path:
        """The run directory, once its meta.json (written just before tick 0) exists."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            found = list(self.runs.glob("*/meta.json"))
            if found:
                return found[0].parent
            assert self.process.poll() is None, self.process.communicate()
            time.sleep(0.01)
        raise AssertionError("the move did not start")

    def signal(self, signum: signal.Signals) -> None:
        os.kill(self.process.pid, signum)

    def finish(self, timeout: float = 30.0) -> tuple[int, str, str]:
        out, err = self.process.communicate(timeout=timeout)
        return self.process.returncode, out, err
