"""The firmware's timing budget (PROTOCOL.md, Link), measured in simulated cycles.

The real firmware on the simulated ATmega328P, its UART traced: each step's span runs
from its request's first start bit to its reply's last stop bit, in the AVR's own time,
so a loaded machine changes nothing here. The budgets are PROTOCOL.md's table's; the
measured figures themselves are scripts/bench_simavr.py's to print.
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from pathlib import Path

import pytest
import serial

from prctl.boards.serial.protocol import FrameDecoder, Status, ZeroReply, decode_reply
from prctl.boards.serial.simavr import SimulatedBridge, round_trips
from tests.protocol.serial_bridge_session import AVR_RIG, exchange
from tests.protocol.serial_examples import ex
from tests.protocol.simavr_board import Built

#: the firmware on the simulated AVR, in wall time
pytestmark = pytest.mark.slow

#: PROTOCOL.md's table: wire and device, at 1 Mbaud, s
BUDGET_S = {"hello": 0.55e-3, "exchange": 0.76e-3, "zero": 0.25e-3}
REPLY_LEN = {"hello": 35, "exchange": 20, "zero": 8}
#: a byte on the wire at 1 Mbaud, 8N1
BYTE_S = 10e-6


@pytest.fixture
def traced(simavr_built: Built, tmp_path: Path) -> Iterator[SimulatedBridge]:
    with SimulatedBridge(
        AVR_RIG, simavr_built.program, simavr_built.firmware, tmp_path / "uart.log", trace=True
    ) as bridge:
        yield bridge


@pytest.fixture
def port(traced: SimulatedBridge) -> Iterator[serial.Serial]:
    opened = serial.serial_for_url(traced.path, baudrate=1_000_000, timeout=2.0)
    yield opened
    opened.close()


@pytest.mark.parametrize("step", sorted(BUDGET_S))
def test_each_step_is_within_its_budget(
    traced: SimulatedBridge, port: serial.Serial, step: str
) -> None:
    for _ in range(5):
        port.write(ex(f"{step}-request"))
        assert len(port.read(REPLY_LEN[step])) == REPLY_LEN[step]
        time.sleep(0.005)
    trips = round_trips(traced.uart())
    assert [(len(t.request), len(t.reply)) for t in trips] == [
        (len(ex(f"{step}-request")), REPLY_LEN[step])
    ] * 5
    # the request came back to back: the host's bytes at the wire's rate
    for trip in trips:
        gaps = [b.t_s - a.t_s for a, b in zip(trip.request, trip.request[1:], strict=False)]
        assert max(gaps) == pytest.approx(BYTE_S, abs=0.2e-6)  # an instruction late, at most
    assert max(t.span_s for t in trips) <= BUDGET_S[step]


def test_requests_back_to_back_lose_no_byte(traced: SimulatedBridge, port: serial.Serial) -> None:
    """Eight EXCHANGEs and a ZERO in one write: 97 bytes at 1 Mbaud, nothing between."""
    burst = b"".join(exchange(seq, (2048 + seq, 2048)) for seq in range(8)) + ex("zero-request")
    port.write(burst)
    replies = FrameDecoder().feed(port.read(8 * 20 + 8))
    assert [f.seq for f in replies] == [*range(8), 2]
    zero = decode_reply(replies[-1])
    # RX_DISCARDED would say the device dropped a byte; the log, that the UART lost one
    assert zero == ZeroReply(Status(0))
    assert traced.overruns() == 0
    assert [w.codes for w in traced.latched()[-9:]] == [(2048 + s, 2048) for s in range(8)] + [
        (2048, 2048)
    ]
