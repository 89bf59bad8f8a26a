"""PROTOCOL.md's worked session and the device's session rules, against both devices.

Each test runs twice: against the Python emulator and against the real firmware on the
simulated ATmega328P (hal/serial-bridge/simavr/), both on a pty and in real time, as a
host sees them: raw frames on pyserial. Where a device answers with what is its own
(its HELLO, its A/D codes, its clock), the test holds it to what PROTOCOL.md says of it;
everything else is the document's bytes. Where the two devices differ, PROTOCOL.md
decides, and the assertion says which one was wrong.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest
import serial

from prctl.boards.serial.emulator import SerialEmulator, rig_hello
from prctl.boards.serial.protocol import (
    ExchangeReply,
    FrameDecoder,
    HelloReply,
    Status,
    decode_reply,
)
from prctl.boards.serial.simavr import SimulatedBridge
from prctl.clock import MonotonicClock
from tests.protocol.serial_bridge_session import AVR_RIG
from tests.protocol.serial_examples import AVR_HELLO, ex, ref_frame
from tests.protocol.simavr_board import Built

#: a reply comes within a millisecond; a loaded machine's pty may hold it for tens
REPLY_S = 2.0
#: longer than the 50 ms watchdog
SILENCE_S = 0.06
#: the loop-back channels' code at 0 V on both devices (PROTOCOL.md, Scaling)
ZERO_AI = 512


@dataclass
class Device:
    name: str
    path: str
    hello: HelloReply
    #: the (theta, xoa) D/A volts the device holds now
    outputs: Callable[[], tuple[float, float]]


@pytest.fixture(params=["emulator", pytest.param("firmware", marks=pytest.mark.slow)])
def device(request: pytest.FixtureRequest, tmp_path: Path) -> Iterator[Device]:
    if request.param == "emulator":
        with SerialEmulator(AVR_RIG, MonotonicClock()) as emulator:
            yield Device("emulator", emulator.path, rig_hello(AVR_RIG), lambda: emulator.outputs)
    else:
        # built only for the firmware's cases (slow: the make and the simulated AVR)
        simavr_built: Built = request.getfixturevalue("simavr_built")
        with SimulatedBridge(
            AVR_RIG, simavr_built.program, simavr_built.firmware, tmp_path / "dac.log"
        ) as bridge:
            yield Device("firmware", bridge.path, AVR_HELLO, lambda: bridge.outputs)


@pytest.fixture
def port(device: Device) -> Iterator[serial.Serial]:
    opened = serial.serial_for_url(device.path, baudrate=1_000_000, timeout=REPLY_S)
    yield opened
    opened.close()


def ask(port: serial.Serial, request: bytes, reply_len: int) -> bytes:
    port.write(request)
    data: bytes = port.read(reply_len)
    assert len(data) == reply_len, f"{len(data)} of {reply_len} reply bytes"
    return data


def quiet(port: serial.Serial, seconds: float = 0.05) -> bytes:
    """What the device sends unasked over `seconds` (PROTOCOL.md: nothing, ever)."""
    port.timeout = seconds
    data: bytes = port.read(100)
    port.timeout = REPLY_S
    return data


def until_zeroed(device: Device) -> bool:
    """Whether the outputs go to 0 V within a loaded machine's while (the simulated AVR
    may run slower than the wall clock then, and the emulator looks every 50 ms)."""
    deadline = time.monotonic() + 20 * REPLY_S
    while device.outputs() != (0.0, 0.0) and time.monotonic() < deadline:
        time.sleep(SILENCE_S)
    return device.outputs() == (0.0, 0.0)


def exchange(port: serial.Serial, request: str, seq: int) -> ExchangeReply:
    data = ask(port, ex(request), 20)
    [frame] = FrameDecoder().feed(data)
    assert frame.seq == seq
    reply = decode_reply(frame)
    assert isinstance(reply, ExchangeReply)
    return reply


def test_the_worked_session(device: Device, port: serial.Serial) -> None:
    """PROTOCOL.md's "Worked examples", in order, with the waits it describes."""
    hello = ask(port, ex("hello-request"), 7 + 15 + len(device.hello.device_id))
    if device.name == "firmware":
        assert hello == ex("hello-reply")
    assert HelloReply.from_payload(hello[5:-2]) == device.hello
    # Not in the document: a watchdog a loaded machine's stall between two requests does
    # not trip (the silence below waits for it, however long)
    patient = ref_frame(0x80, 0x04, (1000).to_bytes(2, "little"))
    assert ask(port, patient, 9) == ref_frame(0x80, 0x84, (1000).to_bytes(2, "little"))

    reply = exchange(port, "exchange-request", 1)
    # the 0 V set at reset, sampled before this request's outputs
    assert reply.ai_codes[0::2] == (ZERO_AI, ZERO_AI)
    assert reply.status == Status(0)
    # code 3071 on a 2**12-step D/A of ±5 V (WIRING.md, the output stage)
    assert device.outputs() == (0.0, -5.0 + 3071 * 10.0 / 4096)

    assert ask(port, ex("zero-request"), 8) == ex("zero-reply")
    assert device.outputs() == (0.0, 0.0)

    reply = exchange(port, "exchange-3-request", 3)
    assert (reply.ai_codes[0::2], reply.status) == ((ZERO_AI, ZERO_AI), Status(0))

    # the host goes quiet: the watchdog zeroes the outputs, and the device says nothing
    assert until_zeroed(device)
    assert quiet(port) == b""
    reply = exchange(port, "exchange-watchdog-request", 4)
    assert reply.status == Status.WATCHDOG_TRIPPED
    assert reply.ai_codes[0::2] == (ZERO_AI, ZERO_AI)  # sampled before seq 4's outputs

    assert ask(port, ex("set-watchdog-0-request"), 9) == ex("set-watchdog-0-reply")
    assert ask(port, ex("set-watchdog-request"), 9) == ex("set-watchdog-reply")

    # garbage, then the HELLO it hides: a HELLO reply reporting the new 100 ms timeout
    hello = ask(port, ex("resync-stream"), len(hello))
    assert HelloReply.from_payload(hello[5:-2]).watchdog_ms == 100


def test_bad_crc_is_reported_once_per_burst(device: Device, port: serial.Serial) -> None:
    bad = bytearray(ex("exchange-request"))
    bad[5] ^= 0x01
    assert ask(port, bytes(bad) * 3, 9) == ref_frame(1, 0xFF, bytes.fromhex("01 02"))
    assert quiet(port) == b""
    assert device.outputs() == (0.0, 0.0)
    # a valid frame re-arms the report
    hello = ask(port, ex("hello-request") + bytes(bad), 7 + 15 + len(device.hello.device_id))
    assert hello[3:5] == bytes.fromhex("00 81")
    assert port.read(9) == ref_frame(1, 0xFF, bytes.fromhex("01 02"))


def test_the_wrong_output_count_is_refused(device: Device, port: serial.Serial) -> None:
    three = ref_frame(3, 0x02, bytes.fromhex("00 08 00 08 00 08"))
    assert ask(port, three, 9) == ref_frame(3, 0xFF, bytes.fromhex("02 02"))
    assert device.outputs() == (0.0, 0.0)


def test_a_frame_behind_a_false_sync_comes_out_when_the_line_goes_quiet(
    port: serial.Serial,
) -> None:
    port.write(b"\xa5\x5a\x3c" + ex("zero-request"))
    # rule 5: after more than 2 ms of silence the false candidate goes, one byte at a time
    assert port.read(8)[:5] == bytes.fromhex("A5 5A 01 02 83")
