"""The board contract bound to the uldaq backend, run by test_contract_uldaq.py in a child.

Only a child can load the fake libuldaq (LD_LIBRARY_PATH is read at start-up), so this
module is not named test_*: the parent runs pytest on it explicitly, inside the child.
The outputs the device holds are the values of the last successful ulAOutArray in the
fake's log (FAKE_ULDAQ_LOG), at the rig's D/A channels: after a paced table too, since
a stop ends with one `a_out_list` of 0 V.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

import prctl.boards.mcc
from prctl.boards import Board
from prctl.clock import MonotonicClock
from prctl.config import RigConfig, load_rig
from tests.contract_suite import *  # noqa: F403
from tests.contract_suite import BoardFactory


def applied_outputs(log: Path, channels: tuple[int, int]) -> tuple[float, float]:
    """`ulAOutArray SERIAL LOW HIGH RANGES FLAGS VALUES -> 0`: the last such line wins."""
    held: dict[int, float] = {}
    for line in log.read_text().splitlines():
        fields = line.split()
        if fields[0] == "ulAOutArray" and fields[-2:] == ["->", "0"]:
            low = int(fields[2])
            for offset, value in enumerate(fields[6].split(",")):
                held[low + offset] = float(value)
    return (held[channels[0]], held[channels[1]])


@pytest.fixture(scope="module")
def rig() -> RigConfig:
    return load_rig("prototype")


@pytest.fixture
def board_factory(rig: RigConfig) -> BoardFactory:
    log = Path(os.environ["FAKE_ULDAQ_LOG"])

    def applied(_board: Board) -> tuple[float, float]:
        return applied_outputs(log, rig.daq.channels.ao)

    return BoardFactory(
        url="uldaq://",
        backend=prctl.boards.mcc,
        rig=rig,
        refused_url="uldaq://?index=x",
        applied=applied,
        # the double's USB-1608GX-2AO has pacers; its scans keep the wall clock
        paced_url="uldaq://",
        clock=MonotonicClock(),
    )
