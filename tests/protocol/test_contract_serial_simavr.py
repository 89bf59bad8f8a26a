"""The serial:// backend keeps the board contract over the real firmware on a simulated AVR.

As test_contract_serial.py does over the emulator, with the firmware built for the
ATmega328P running under simavr (hal/serial-bridge/simavr/); what the device holds is
read from the simulated board's log of latched MCP4922 words.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest

import prctl.boards.serial
from prctl.boards.serial.simavr import SimulatedBridge
from tests.contract_suite import *  # noqa: F403
from tests.contract_suite import BoardFactory
from tests.protocol.serial_bridge_session import rig_with
from tests.protocol.simavr_board import Built
from tests.protocol.test_contract_serial import TOLERANCE_V

#: the firmware on the simulated AVR, in wall time
pytestmark = pytest.mark.slow

#: the contract holds a board's reported ranges to the rig's: this rig declares the
#: ATmega328P bridge's own A/D, 10-bit over ±5.12 V (PROTOCOL.md, HELLO)
AVR_OWN_RIG = rig_with(ai_bits=10, ai_range=["-5.12 V", "5.12 V"])


@pytest.fixture
def board_factory(simavr_built: Built, tmp_path: Path) -> Iterator[BoardFactory]:
    with SimulatedBridge(
        AVR_OWN_RIG, simavr_built.program, simavr_built.firmware, tmp_path / "dac.log"
    ) as bridge:
        yield BoardFactory(
            url=f"serial://{bridge.path}?timeout=500ms",
            backend=prctl.boards.serial,
            rig=AVR_OWN_RIG,
            refused_url="serial://",
            applied=lambda _board: bridge.outputs,
            tolerance_v=TOLERANCE_V,
        )
