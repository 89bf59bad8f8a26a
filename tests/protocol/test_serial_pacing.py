"""Protocol version 2 on the device: the firmware plays a queued table on its own clock.

The version 2 firmware (`make PROTOCOL=2`) on the simulated ATmega328P, asked with raw
frames from the tests' own encoder (the host side speaks version 1 only, so far):
PROTOCOL.md's version 2 examples byte for byte, a table played one entry per period
whatever the host does meanwhile, as the log of latched D/A words shows in simulated
time, and the device zeroing by itself on an underrun, a ZERO or a silent host.
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
import serial

from prctl.boards.serial.protocol import FrameDecoder
from prctl.boards.serial.simavr import Latch, SimulatedBridge
from tests.protocol.serial_bridge_session import AVR_RIG, set_watchdog, set_watchdog_reply
from tests.protocol.serial_examples import PACED, ex, ref_frame
from tests.protocol.simavr_board import Built

#: the firmware on the simulated AVR, in wall time
pytestmark = pytest.mark.slow

QUEUE, START, ROWS = 0x05, 0x06, 0x07
UNDERRUN = 0x08
ZERO_CODES = (2048, 2048)
PERIOD_S = 0.010
#: an entry plays on the device's 1 ms tick, a turn of its main loop late at most
JITTER_S = 0.3e-3
#: an entry's codes are applied after its inputs are sampled: four conversions and a bit
CONVERSIONS_S = 4 * 104e-6 + 25e-6


def u16(*values: int) -> bytes:
    return b"".join(v.to_bytes(2, "little") for v in values)


def table(n: int) -> list[tuple[int, int]]:
    """`n` entries, none of them 0 V (which the device's own zeroing writes)."""
    return [(2048 + 20 * k, 2048 - 20 * k) for k in range(1, n + 1)]


@pytest.fixture
def bridge(simavr_built_v2: Built, tmp_path: Path) -> Iterator[SimulatedBridge]:
    with SimulatedBridge(
        AVR_RIG, simavr_built_v2.program, simavr_built_v2.firmware, tmp_path / "dac.log"
    ) as running:
        yield running


@pytest.fixture
def port(bridge: SimulatedBridge) -> Iterator[serial.Serial]:
    opened = serial.serial_for_url(bridge.path, baudrate=1_000_000, timeout=2.0)
    yield opened
    opened.close()


def ask(port: serial.Serial, request: bytes) -> bytes:
    """The one reply frame to `request`, whole."""
    port.write(request)
    decoder = FrameDecoder()
    frames = decoder.feed(port.read(7))
    while not frames:
        more = port.read(1)
        assert more, "no reply"
        frames = decoder.feed(more)
    [frame] = frames
    return frame.encode()


def queue(port: serial.Serial, seq: int, first: int, entries: list[tuple[int, int]]) -> bytes:
    payload = u16(first) + b"".join(u16(*e) for e in entries)
    return ask(port, ref_frame(seq, QUEUE, payload))


def played(bridge: SimulatedBridge, after_s: float) -> list[Latch]:
    return [w for w in bridge.latched() if w.t_s > after_s]


def until(condition: object, seconds: float = 30.0) -> None:
    """Waits for `condition()` (the simulated AVR may run slow on a busy machine)."""
    assert callable(condition)
    deadline = time.monotonic() + seconds
    while not condition() and time.monotonic() < deadline:
        time.sleep(0.02)
    assert condition()


def test_the_documents_version_2_examples(port: serial.Serial) -> None:
    for name in sorted(PACED - {n for n in PACED if n.endswith("-reply")}):
        step = name.removesuffix("-request")
        assert ask(port, ex(name)) == ex(f"{step}-reply"), step


def test_hello_says_version_2(port: serial.Serial) -> None:
    reply = ask(port, ex("hello-request"))
    assert reply[5] == 2
    assert reply[6:-2] == ex("hello-reply")[6:-2]  # the rest is version 1's


def test_a_table_plays_one_entry_per_period_whatever_the_host_does(
    bridge: SimulatedBridge, port: serial.Serial
) -> None:
    entries = table(30)
    assert ask(port, set_watchdog(1, 1000)) == set_watchdog_reply(1, 1000)
    assert queue(port, 2, 0, entries[:15])[5:7] == u16(15)
    assert queue(port, 3, 15, entries[15:])[5:8] == u16(30) + bytes((34,))
    started = bridge.latched()[-1].t_s
    assert ask(port, ref_frame(4, START, u16(10, 30))) == ref_frame(4, 0x86, bytes((64, 32)))
    time.sleep(0.15)  # the host stalls; the device plays on
    rows: list[bytes] = []
    seq = 5
    while len(rows) < 30:
        reply = ask(port, ref_frame(seq, ROWS, bytes((4,))))
        assert reply[5] == 0  # no flag: nothing lost, no underrun
        rows += [reply[7 + 14 * k : 7 + 14 * (k + 1)] for k in range(reply[6])]
        seq += 1
        time.sleep(0.01)
    latches = played(bridge, started)
    assert [w.codes for w in latches] == entries
    for before, after in itertools.pairwise(latches):
        assert after.t_s - before.t_s == pytest.approx(PERIOD_S, abs=JITTER_S)
    assert [int.from_bytes(r[:2], "little") for r in rows] == list(range(30))
    stamps = [int.from_bytes(r[2:6], "little") * 1e-6 for r in rows]
    for earlier, later in itertools.pairwise(stamps):
        assert later - earlier == pytest.approx(PERIOD_S, abs=JITTER_S)
    # each row's theta loop-back reads the entry before it, applied a period earlier:
    # code round((0.4 v + 2.048 V) / 4.096 V x 1024), v = -5 V + c x 10 V / 4096
    for row, (code, _) in zip(rows[1:], entries, strict=False):
        volts = -5.0 + code * 10.0 / 4096
        assert int.from_bytes(row[6:8], "little") == round((0.4 * volts + 2.048) / 4.096 * 1024)


def test_an_underrun_zeroes_by_itself(bridge: SimulatedBridge, port: serial.Serial) -> None:
    assert ask(port, set_watchdog(1, 1000)) == set_watchdog_reply(1, 1000)
    queue(port, 2, 0, table(5))
    started = bridge.latched()[-1].t_s
    ask(port, ref_frame(3, START, u16(10, 30)))
    until(lambda: len(played(bridge, started)) == 6)
    latches = played(bridge, started)
    assert [w.codes for w in latches] == [*table(5), ZERO_CODES]
    # the sixth entry fell due a period after the fifth, whose latch came after its four
    # conversions, and there was none
    gap = PERIOD_S - CONVERSIONS_S
    assert latches[5].t_s - latches[4].t_s == pytest.approx(gap, abs=JITTER_S)
    reply = ask(port, ref_frame(4, ROWS, bytes((4,))))
    assert reply[5] == UNDERRUN
    assert reply[6] == 0  # ZERO's doing: the rows went with the table


def test_zero_stops_the_table(bridge: SimulatedBridge, port: serial.Serial) -> None:
    assert ask(port, set_watchdog(1, 1000)) == set_watchdog_reply(1, 1000)
    queue(port, 2, 0, table(15))
    started = bridge.latched()[-1].t_s
    ask(port, ref_frame(3, START, u16(10, 15)))
    until(lambda: len(played(bridge, started)) >= 3)
    assert ask(port, ex("zero-request")) == ex("zero-reply")
    stopped = bridge.latched()[-1]
    assert stopped.codes == ZERO_CODES
    time.sleep(0.2)
    assert bridge.latched()[-1] == stopped  # nothing played after it
    # and the next table starts again from index 0
    assert queue(port, 4, 0, table(1))[5:7] == u16(1)


def test_a_silent_host_trips_the_watchdog_mid_table(
    bridge: SimulatedBridge, port: serial.Serial
) -> None:
    # 300 ms of table; the watchdog's 50 ms by default
    assert queue(port, 1, 0, table(30)[:15])[5:7] == u16(15)
    assert queue(port, 2, 15, table(30)[15:])[5:7] == u16(30)
    started = bridge.latched()[-1].t_s
    assert ask(port, ref_frame(3, START, u16(10, 30))) == ref_frame(3, 0x86, bytes((64, 32)))
    until(lambda: ZERO_CODES in [w.codes for w in played(bridge, started)])
    latches = played(bridge, started)
    assert [w.codes for w in latches[:-1]] == table(len(latches) - 1)
    assert latches[-1].codes == ZERO_CODES
    # the last request was START, a tick before the first entry: more than 50 ms after
    # it, on the 1 ms tick, the device zeroes, and nothing plays after
    assert 0.049 - CONVERSIONS_S < latches[-1].t_s - latches[0].t_s < 0.051
    time.sleep(0.1)
    assert played(bridge, started) == latches
