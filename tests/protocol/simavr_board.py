"""The real firmware on a simulated ATmega328P (hal/serial-bridge/simavr/), for the tests.

`build` makes the simulated board and the firmware into a directory of the test's own;
it fails, not skips, without simavr or avr-gcc: .ci/run installs both.
"""

from __future__ import annotations

import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

import pytest

from tests.protocol.serial_examples import BRIDGE, FIRMWARE

SIMAVR = BRIDGE / "simavr"


@dataclass(frozen=True)
class Built:
    program: Path
    firmware: Path


def make(directory: Path, *args: str) -> str:
    run = subprocess.run(
        ["make", "-C", str(directory), "--no-print-directory", *args],
        capture_output=True,
        text=True,
        check=False,
        timeout=300,
    )
    if run.returncode != 0:
        pytest.fail(f"make {' '.join(args)} in {directory} failed:\n{run.stdout}\n{run.stderr}")
    return run.stdout


def build(out: Path, protocol: int = 1) -> Built:
    """The simulated board, and the firmware speaking protocol version `protocol`."""
    for tool in ("make", "cc", "avr-gcc"):
        if shutil.which(tool) is None:
            pytest.fail(f"{tool} is not installed; .ci/run installs what the firmware needs")
    make(FIRMWARE, "all", f"BUILD={out / 'firmware'}", f"PROTOCOL={protocol}")
    make(SIMAVR, "program", f"BUILD={out / 'sim'}")
    return Built(out / "sim" / "serial-bridge-sim", out / "firmware" / "serial-bridge.elf")
