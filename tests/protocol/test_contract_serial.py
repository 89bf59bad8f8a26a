"""The serial:// backend keeps the board contract (tests/contract_suite.py), over the emulator.

Each contract test opens the backend on a fresh emulator's pseudo-terminal; what the
device holds is read from the emulator, which outlives the board's `close`.
"""

from __future__ import annotations

from collections.abc import Iterator

import pytest

import prctl.boards.serial
from prctl.boards.serial.emulator import SerialEmulator
from prctl.clock import VirtualClock
from prctl.config import load_rig
from tests.contract_suite import *  # noqa: F403
from tests.contract_suite import BoardFactory

#: the host's nominal code scaling against the 2**n-step converters, plus a D/A LSB
TOLERANCE_V = 2 * 10.0 / 4096


@pytest.fixture
def board_factory() -> Iterator[BoardFactory]:
    rig = load_rig("prototype")
    clock = VirtualClock()
    with SerialEmulator(rig, clock) as emulator:
        yield BoardFactory(
            # pty round trips on a loaded machine can take tens of ms; none is measured
            url=f"serial://{emulator.path}?timeout=500ms",
            backend=prctl.boards.serial,
            rig=rig,
            refused_url="serial://",
            applied=lambda _board: emulator.outputs,
            tolerance_v=TOLERANCE_V,
            clock=clock,
        )
