"""The serial:// backend's exact byte exchanges, and every line fault it must catch.

The sessions are scripted on a double of the port (serial_bridge_session.py explains
the script); opening, the reply timeout and the bridges refused at open are in
test_serialbridge_open.py.
"""

from __future__ import annotations

import pytest

from prctl.boards.serial.board import ZERO_ATTEMPTS, SerialBridgeBoard
from prctl.errors import BoardError, BoardTimeoutError
from tests.protocol.serial_bridge_session import (
    AT_REST,
    EXCHANGE,
    GIVEN,
    NAME,
    OPEN,
    SOME_AI,
    Rig,
    add,
    avr_volts,
    exchange,
    exchange_reply,
    rig_with,
    set_watchdog,
    set_watchdog_reply,
    zero,
    zero_reply,
)
from tests.protocol.serial_examples import ex, ref_frame

# ---------------------------------------------------------------------------------
# Exact exchanges


def test_open_is_hello_set_watchdog_zero(opened: Rig) -> None:
    info = opened.board.info
    assert (info.backend, info.product, info.serial) == ("serial", "prctl-avr/1.0", "/dev/fake")
    assert (info.ai_bits, info.ao_bits) == (10, 12)
    assert info.ai_range_v == (-5.12, 5.12)
    assert info.ao_range_v == (-5.0, 5.0)


def test_the_watchdog_option_is_what_set_watchdog_sends() -> None:
    script = [
        (ex("hello-request"), ex("hello-reply")),
        (set_watchdog(1, 120), set_watchdog_reply(1, 120)),
        (zero(2), zero_reply(2)),
    ]
    Rig(script, url=GIVEN + "&watchdog=120ms").port.assert_done()


def test_the_documented_session_write_read_and_the_watchdog_report(opened: Rig) -> None:
    """PROTOCOL.md's worked example from seq 3: theta +2.5 V, xoa −2.5 V, then a trip."""
    add(
        opened,
        (ex("exchange-3-request"), ex("exchange-3-reply")),
        (ex("exchange-watchdog-request"), ex("exchange-watchdog-reply")),
        (zero(5), zero_reply(5)),
    )
    opened.board.write_outputs(2.5, -2.5)
    with pytest.raises(BoardError, match="watchdog") as raised:
        opened.board.read_inputs()  # re-sends the written codes: a plain read
    assert not isinstance(raised.value, BoardTimeoutError)
    assert str(raised.value).startswith(NAME)
    assert str(raised.value).endswith("outputs zeroed")


def test_read_inputs_is_an_exchange_of_the_last_codes(opened: Rig) -> None:
    add(
        opened,
        (exchange(3, AT_REST), exchange_reply(3, SOME_AI)),
        (exchange(4, (3071, 1024)), exchange_reply(4, SOME_AI)),
        (exchange(5, (3071, 1024)), exchange_reply(5, (761, 650, 262, 433))),
        (zero(6), zero_reply(6)),
    )
    assert opened.board.read_inputs() == pytest.approx(tuple(avr_volts(c) for c in SOME_AI))
    opened.board.write_outputs(2.5, -2.5)
    # the loop-back channels show the written outputs, sampled by the read's own exchange
    assert opened.board.read_inputs() == pytest.approx(
        (avr_volts(761), avr_volts(650), avr_volts(262), avr_volts(433))
    )
    opened.board.zero()


def test_inputs_follow_the_rigs_channel_numbers() -> None:
    rig = rig_with(ai_bits=10, channels={"ai": [3, 2, 1, 0], "ao": [1, 0]})
    board = Rig(
        [
            *OPEN,
            (exchange(3, AT_REST), exchange_reply(3, (100, 200, 300, 400))),
            (exchange(4, (3071, 2048)), exchange_reply(4, SOME_AI)),  # xoa is D/A channel 0
        ],
        rig,
    )
    assert board.board.read_inputs() == pytest.approx(
        tuple(avr_volts(c) for c in (400, 300, 200, 100))
    )
    board.board.write_outputs(0.0, 2.5)
    board.port.assert_done()


def test_outputs_are_clamped_to_the_rigs_range_before_coding(opened: Rig) -> None:
    add(opened, (exchange(3, (4095, 0)), exchange_reply(3, SOME_AI)))
    opened.board.write_outputs(7.0, -12.0)


def test_close_zeroes_then_closes_the_port(opened: Rig) -> None:
    add(opened, (ex("exchange-3-request"), ex("exchange-3-reply")), (zero(4), zero_reply(4)))
    opened.board.write_outputs(2.5, -2.5)
    opened.board.close()
    assert opened.port.closed
    opened.board.close()  # once only: no second ZERO on the closed port


# ---------------------------------------------------------------------------------
# Line faults during a move: each is raised as a board fault, after ZERO was tried


def moved(opened: Rig) -> SerialBridgeBoard:
    add(opened, (ex("exchange-3-request"), ex("exchange-3-reply")))
    opened.board.write_outputs(2.5, -2.5)
    return opened.board


def failing_read(opened: Rig, reply: bytes, *, zero_ok: bool = True) -> BoardError:
    board = moved(opened)
    add(opened, (ex("exchange-watchdog-request"), reply))
    add(opened, (zero(5), zero_reply(5) if zero_ok else b""))
    if not zero_ok:
        add(opened, (zero(6), b""))
    with pytest.raises(BoardError) as raised:
        board.read_inputs()
    assert opened.port.resets >= 1  # the input was dropped before ZERO
    return raised.value


def corrupt(frame: bytes, k: int) -> bytes:
    return frame[:k] + bytes((frame[k] ^ 0x10,)) + frame[k + 1 :]


GOOD = exchange_reply(4, SOME_AI)


def test_a_corrupted_reply_fails_its_crc_and_times_out(opened: Rig) -> None:
    error = failing_read(opened, corrupt(GOOD, 8))
    assert isinstance(error, BoardTimeoutError)
    assert "1 bad CRCs" in str(error) and "outputs zeroed" in str(error)


def test_a_dropped_byte_never_completes_the_reply(opened: Rig) -> None:
    error = failing_read(opened, GOOD[:9] + GOOD[10:])
    assert isinstance(error, BoardTimeoutError)
    assert "19 bytes discarded" in str(error) and "outputs zeroed" in str(error)


def test_a_silent_device_times_out_within_the_timeout(opened: Rig) -> None:
    board = moved(opened)
    add(opened, (ex("exchange-watchdog-request"), b""), (zero(5), zero_reply(5)))
    before = opened.time.t
    with pytest.raises(BoardTimeoutError, match="no reply to EXCHANGE") as raised:
        board.read_inputs()
    assert "0 bytes discarded" in str(raised.value)
    # the URL's 3 ms, then the ZERO's round trip (instant here)
    assert opened.time.t - before == pytest.approx(0.003)


def test_a_dead_device_says_zeroing_failed_too(opened: Rig) -> None:
    error = failing_read(opened, b"", zero_ok=False)
    assert isinstance(error, BoardTimeoutError)
    assert "zeroing the outputs failed too" in str(error)
    assert ZERO_ATTEMPTS == 2  # the script expected two ZERO attempts


def test_a_wrong_sequence_number_is_a_fault(opened: Rig) -> None:
    error = failing_read(opened, exchange_reply(3, SOME_AI))
    assert not isinstance(error, BoardTimeoutError)
    assert "sequence 3" in str(error) and "outputs zeroed" in str(error)


def test_an_error_reply_is_a_fault(opened: Rig) -> None:
    error = failing_read(opened, ref_frame(4, 0xFF, bytes((0x01, EXCHANGE))))
    assert "device refused EXCHANGE: BAD_CRC" in str(error)


def test_a_clamped_code_report_is_a_fault(opened: Rig) -> None:
    error = failing_read(opened, exchange_reply(4, SOME_AI, status=0x02))
    assert "clamped" in str(error)


def test_an_impossible_ad_code_is_a_fault(opened: Rig) -> None:
    error = failing_read(opened, exchange_reply(4, (512, 1024, 512, 512)))
    assert "A/D reading out of range" in str(error)


def test_a_late_reply_fails_the_first_zero_and_the_second_lands(opened: Rig) -> None:
    board = moved(opened)
    add(
        opened,
        (ex("exchange-watchdog-request"), b""),
        (zero(5), GOOD),  # the reply to seq 4 arrives only now
        (zero(6), zero_reply(6)),
    )
    with pytest.raises(BoardTimeoutError, match="outputs zeroed"):
        board.read_inputs()


def test_garbage_before_a_reply_is_skipped(opened: Rig) -> None:
    garbage = bytes.fromhex("5A A5 A5 5A FF 00 13")  # a false sync with a length over 64
    add(opened, (exchange(3, AT_REST), garbage + exchange_reply(3, SOME_AI)))
    assert opened.board.read_inputs() == pytest.approx(tuple(avr_volts(c) for c in SOME_AI))


def test_a_reply_behind_a_false_sync_is_found_after_the_stall(opened: Rig) -> None:
    # A5 5A 30 claims a 48-byte payload and swallows the real reply behind it: the
    # 2 ms of silence that follow make the decoder rescan and find it.
    add(opened, (exchange(3, AT_REST), bytes.fromhex("A5 5A 30") + exchange_reply(3, SOME_AI)))
    before = opened.time.t
    assert opened.board.read_inputs() == pytest.approx(tuple(avr_volts(c) for c in SOME_AI))
    assert opened.time.t - before == pytest.approx(0.002)


def test_a_noisy_line_report_is_counted_not_raised(opened: Rig) -> None:
    add(opened, (exchange(3, AT_REST), exchange_reply(3, SOME_AI, status=0x04)))
    opened.board.read_inputs()
    assert opened.board.counts.rx_discarded == 1


def test_a_trip_while_idle_at_0v_is_counted_not_raised(opened: Rig) -> None:
    """Every EXCHANGE arms the watchdog, so one trips while the operator confirms."""
    add(opened, (exchange(3, AT_REST), exchange_reply(3, SOME_AI, status=0x01)))
    opened.board.read_inputs()
    assert opened.board.counts.idle_trips == 1


def test_a_non_finite_command_is_a_fault_before_any_exchange(opened: Rig) -> None:
    add(opened, (zero(3), zero_reply(3)))
    with pytest.raises(BoardError, match=r"not a finite voltage.*outputs zeroed"):
        opened.board.write_outputs(float("nan"), 0.0)
