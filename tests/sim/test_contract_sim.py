"""The simulated board keeps the board contract (tests/contract_suite.py).

While the board is open its outputs are observed through the loop-back channels A/D 0
and 2 (docs/design.md §5); a closed board cannot be read, so then the D/A state behind them is.
"""

from __future__ import annotations

from typing import cast

import pytest

import prctl.boards.sim
from prctl.boards import Board
from prctl.boards.sim.board import SimBoard
from prctl.config import RigConfig, load_rig
from tests.contract_suite import *  # noqa: F403
from tests.contract_suite import BoardFactory


def applied(board: Board) -> tuple[float, float]:
    sim = cast(SimBoard, board)
    if sim._closed:
        return sim._ao
    ai0, _, ai2, _ = board.read_inputs()
    return (ai0, ai2)


@pytest.fixture(scope="module")
def rig() -> RigConfig:
    return load_rig("prototype")


def loopback_tolerance(rig: RigConfig) -> float:
    """One step of the D/A and one of the A/D reading it back (V)."""
    span = rig.daq.ao_range[1] - rig.daq.ao_range[0]
    return float(span / 2**rig.daq.ao_bits + span / 2**rig.daq.ai_bits)


@pytest.fixture
def board_factory(rig: RigConfig) -> BoardFactory:
    return BoardFactory(
        url="sim://?seed=1",
        backend=prctl.boards.sim,
        rig=rig,
        refused_url="sim://?noise=2",
        applied=applied,
        tolerance_v=loopback_tolerance(rig),
        paced_url="sim://?seed=1&pacing=board",
    )
