"""The serial-bridge emulator on a real pseudo-terminal: its bytes, its watchdog, its plant.

The host side is the real serial:// backend (pyserial on /dev/pts/N) except where a
test writes raw frames to check the emulator's own answers against PROTOCOL.md's.
Host and emulator share a `VirtualClock`, so the plant's time is the test's.
"""

from __future__ import annotations

import functools
from collections.abc import Iterator
from dataclasses import dataclass
from typing import ClassVar

import pytest
import serial

from prctl.boards import open_board
from prctl.boards.serial.board import SerialBridgeBoard
from prctl.boards.serial.emulator import SerialEmulator, rig_hello
from prctl.boards.serial.protocol import (
    ErrorCode,
    ErrorReply,
    HelloReply,
    MsgType,
    Reply,
    Request,
    ZeroReply,
)
from prctl.boards.sim.board import SimBoard
from prctl.clock import MonotonicClock, VirtualClock
from prctl.config import RigConfig, load_rig
from prctl.errors import BoardError, BoardOpenError, BoardUrlError
from tests.protocol.serial_examples import ex, ref_frame
from tests.unit.cli import prctl

LSB = 10.0 / 4096
#: pty round trips on a loaded machine can take tens of ms; nothing here measures them
SLACK = "?timeout=500ms"


@functools.cache
def prototype() -> RigConfig:
    return load_rig("prototype")


@pytest.fixture
def clock() -> VirtualClock:
    return VirtualClock()


@pytest.fixture
def emulator(clock: VirtualClock) -> Iterator[SerialEmulator]:
    with SerialEmulator(prototype(), clock) as emu:
        yield emu


@pytest.fixture
def board(emulator: SerialEmulator, clock: VirtualClock) -> Iterator[SerialBridgeBoard]:
    opened = open_board(f"serial://{emulator.path}{SLACK}", prototype(), clock)
    assert isinstance(opened, SerialBridgeBoard)
    with opened:
        yield opened


@pytest.fixture
def raw(emulator: SerialEmulator) -> Iterator[serial.Serial]:
    port = serial.serial_for_url(emulator.path, baudrate=1_000_000, timeout=2.0)
    yield port
    port.close()


def ask(port: serial.Serial, frame: bytes, reply_len: int) -> bytes:
    port.write(frame)
    data: bytes = port.read(reply_len)
    return data


# ---------------------------------------------------------------------------------
# The emulator's own answers


def test_hello_describes_the_rigs_converters(raw: serial.Serial) -> None:
    data = ask(raw, ex("hello-request"), 7 + 15 + len("prctl-emulator/1 prototype"))
    assert data[:5] == bytes.fromhex("A5 5A 29 00 81")
    # version 1, 4 A/D, 2 D/A, 12 and 12 bits, ±5000 mV twice, 50 ms
    assert data[5:20] == bytes.fromhex("01 04 02 0C 0C 78 EC 88 13 78 EC 88 13 32 00")
    assert data[20:-2] == b"prctl-emulator/1 prototype"
    assert rig_hello(prototype()) == HelloReply.from_payload(data[5:-2])


def test_zero_and_a_refused_watchdog_are_the_documents_bytes(raw: serial.Serial) -> None:
    assert ask(raw, ex("zero-request"), 8) == ex("zero-reply")
    assert ask(raw, ex("set-watchdog-0-request"), 9) == ex("set-watchdog-0-reply")
    assert ask(raw, ex("set-watchdog-request"), 9) == ex("set-watchdog-reply")


def test_a_code_over_full_scale_is_clamped_and_flagged(
    raw: serial.Serial, emulator: SerialEmulator
) -> None:
    data = ask(raw, ref_frame(7, 0x02, bytes.fromhex("FF FF 00 08")), 20)
    assert data[3:5] == bytes.fromhex("07 82")
    assert data[-3] == 0x02  # OUTPUT_CLAMPED
    assert emulator.outputs == pytest.approx((5.0 - LSB, 0.0))


def test_a_corrupted_request_is_refused_once_and_changes_nothing(
    raw: serial.Serial, emulator: SerialEmulator
) -> None:
    bad = bytearray(ex("exchange-request"))
    bad[6] ^= 0x01
    assert ask(raw, bytes(bad) + bytes(bad), 7 + 2) == ref_frame(1, 0xFF, bytes.fromhex("01 02"))
    raw.timeout = 0.1
    assert raw.read(1) == b""  # one BAD_CRC per burst
    assert emulator.outputs == (0.0, 0.0)


def test_the_emulator_takes_no_faults_behind_its_converters(clock: VirtualClock) -> None:
    with pytest.raises(BoardUrlError, match="without faults"):
        SerialEmulator(prototype(), clock, "sim://?fault=ai-error")


# ---------------------------------------------------------------------------------
# Through the backend


def test_the_plant_is_the_simulators(board: SerialBridgeBoard, clock: VirtualClock) -> None:
    """The same commands at the same times read the same as on a sim:// board."""
    reference = open_board("sim://", prototype(), clock)
    commands = [(2.0, -1.5)] * 30 + [(-1.0, 2.5)] * 30 + [(0.0, 0.0)] * 20
    for k, (theta, xoa) in enumerate(commands):
        clock.sleep_until(0.01 * (k + 1))
        over_serial, direct = board.read_inputs(), reference.read_inputs()
        # the host's nominal scaling reads up to one LSB high (PROTOCOL.md, Scaling)
        assert over_serial == pytest.approx(direct, abs=1.01 * LSB)
        board.write_outputs(theta, xoa)
        reference.write_outputs(theta, xoa)
    assert abs(direct[1]) > 0.05 and abs(direct[3]) > 0.05  # both axes moved


def test_the_loop_back_shows_the_last_write(board: SerialBridgeBoard, clock: VirtualClock) -> None:
    board.write_outputs(1.25, -0.5)
    clock.sleep_until(0.01)
    ai0, _, ai2, _ = board.read_inputs()
    assert (ai0, ai2) == pytest.approx((1.25, -0.5), abs=1.5 * LSB)


def test_a_silence_while_driving_trips_the_watchdog(
    board: SerialBridgeBoard, emulator: SerialEmulator, clock: VirtualClock
) -> None:
    board.write_outputs(2.0, -2.0)
    clock.sleep_until(clock.now() + 0.051)
    with pytest.raises(BoardError, match=r"watchdog zeroed the outputs.*outputs zeroed"):
        board.read_inputs()
    assert emulator.outputs == (0.0, 0.0)
    assert emulator.answered["ZeroRequest"] == 2  # one at open, one after the fault


def test_within_the_watchdog_nothing_trips(
    board: SerialBridgeBoard, emulator: SerialEmulator, clock: VirtualClock
) -> None:
    board.write_outputs(2.0, -2.0)
    clock.sleep_until(clock.now() + 0.049)
    board.read_inputs()
    assert emulator.outputs == pytest.approx((2.0, -2.0), abs=LSB)


def test_a_trip_after_the_plant_ran_is_applied_when_it_fell_due(
    board: SerialBridgeBoard, emulator: SerialEmulator, clock: VirtualClock
) -> None:
    """The plant ran with the outputs for the 50 ms and coasted at 0 V after, as sim://."""
    reference = open_board("sim://", prototype(), clock)
    assert isinstance(reference, SimBoard)
    volts = -5.0 + 819 * LSB  # about -3 V, the same code in both scalings
    board.write_outputs(volts, 0.0)
    reference.write_outputs(volts, 0.0)
    clock.sleep_until(0.05)
    reference.read_inputs()
    reference.zero()
    clock.sleep_until(1.0)
    with pytest.raises(BoardError, match="watchdog"):
        board.read_inputs()
    reference.read_inputs()
    assert emulator.plant.theta == pytest.approx(reference.plant.theta, rel=1e-9)
    assert emulator.plant.theta < -0.005


def test_an_idle_trip_at_0v_is_no_fault(board: SerialBridgeBoard, clock: VirtualClock) -> None:
    board.read_inputs()  # arms the watchdog, as the start-pose reads do
    clock.sleep_until(clock.now() + 5.0)  # the operator reads the plan
    board.read_inputs()
    assert board.counts.idle_trips == 1


def test_garbage_on_the_line_is_skipped(board: SerialBridgeBoard, emulator: SerialEmulator) -> None:
    emulator.inject(bytes.fromhex("5A A5 A5 5A FF 00 13 37"))
    assert board.read_inputs() == pytest.approx((0.0,) * 4, abs=LSB)


def test_a_stale_frame_on_the_line_is_a_fault_that_zeroes(
    board: SerialBridgeBoard, emulator: SerialEmulator
) -> None:
    board.write_outputs(1.0, 1.0)
    emulator.inject(ref_frame(0, 0x83, b"\x00"))  # a ZERO reply nobody asked for
    with pytest.raises(BoardError, match=r"sequence 0.*outputs zeroed"):
        board.read_inputs()
    assert emulator.outputs == (0.0, 0.0)


def test_a_second_host_is_refused_while_one_holds_the_port(
    board: SerialBridgeBoard, emulator: SerialEmulator, clock: VirtualClock
) -> None:
    with pytest.raises(BoardOpenError, match="held by another program"):
        open_board(f"serial://{emulator.path}", prototype(), clock)
    board.read_inputs()  # the first one is unharmed


def test_an_unplugged_bridge_is_a_fault(clock: VirtualClock) -> None:
    emulator = SerialEmulator(prototype(), clock).start()
    board = open_board(f"serial://{emulator.path}{SLACK}", prototype(), clock)
    emulator.stop()  # its end of the pty is gone, as a bridge pulled from USB
    with pytest.raises(BoardError, match=r"still plugged in.*zeroing the outputs failed too"):
        board.read_inputs()
    with pytest.raises(BoardError, match="zeroing the outputs failed"):
        board.close()
    with pytest.raises(BoardError, match="closed"):
        board.read_inputs()


def test_prctl_zero_zeroes_a_bridge_left_driven() -> None:
    """The service's stop hook, on a bridge whose outputs an earlier host left driven."""
    with SerialEmulator(prototype(), MonotonicClock()) as emulator:
        port = serial.serial_for_url(emulator.path, baudrate=1_000_000, timeout=2.0)
        # the longest watchdog (1000 ms), so that the outputs are still driven when
        # checked below, however late a loaded machine lets the test look
        assert ask(port, ref_frame(0, 0x04, bytes.fromhex("E8 03")), 9)[4] == 0x84  # its reply
        ask(port, ref_frame(1, 0x02, bytes.fromhex("FF 0B 00 04")), 20)  # +2.5 V, -2.5 V
        port.close()
        assert emulator.outputs == pytest.approx((2.5, -2.5), abs=LSB)
        result = prctl("zero", "--board", f"serial://{emulator.path}{SLACK}")
        assert result.returncode == 0, result.stderr
        assert "every D/A output at 0 V" in result.stdout
        assert emulator.outputs == (0.0, 0.0)
        assert emulator.answered["ZeroRequest"] == 2  # at open and at close


@dataclass(frozen=True)
class _Untaught(Request[ZeroReply]):
    """A request the host side could register before the emulator learns to answer it."""

    TYPE: ClassVar[MsgType] = MsgType.ZERO_REPLY
    REPLY: ClassVar[type[Reply]] = ZeroReply

    def payload(self) -> bytes:
        return b""


def test_a_request_the_emulator_was_not_taught_is_refused_as_unknown(
    emulator: SerialEmulator,
) -> None:
    answer = emulator.reply_to(_Untaught())
    assert answer == ErrorReply(ErrorCode.UNKNOWN_TYPE, MsgType.ZERO_REPLY)
