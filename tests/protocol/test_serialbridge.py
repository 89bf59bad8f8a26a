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


#: the D/A codes of write_outputs(2.5, -2.5) on this rig
MOVED = (3071, 1024)


def moved(opened: Rig) -> SerialBridgeBoard:
    add(opened, (ex("exchange-3-request"), ex("exchange-3-reply")))
    opened.board.write_outputs(2.5, -2.5)
    return opened.board


def failing_read(opened: Rig, *replies: bytes, zero_ok: bool = True) -> BoardError:
    """A read after `moved` whose EXCHANGEs (seq 4, then its retries) get `replies`."""
    board = moved(opened)
    add(opened, *((exchange(4 + k, MOVED), reply) for k, reply in enumerate(replies)))
    seq = 4 + len(replies)
    if zero_ok:
        add(opened, (zero(seq), zero_reply(seq)))
    else:  # every attempt of every ZERO unanswered
        add(opened, *((zero(seq + k), b"") for k in range(ZERO_ATTEMPTS * ATTEMPTS)))
    with pytest.raises(BoardError) as raised:
        board.read_inputs()
    assert opened.port.resets >= 1  # the input was dropped before ZERO
    opened.port.assert_done()
    return raised.value


def corrupt(frame: bytes, k: int) -> bytes:
    return frame[:k] + bytes((frame[k] ^ 0x10,)) + frame[k + 1 :]


def good(seq: int, ai: tuple[int, ...] = SOME_AI) -> bytes:
    return exchange_reply(seq, ai)


GOOD = good(4)
OTHER_AI = (761, 650, 262, 433)
#: the waits of one EXCHANGE's attempts on the scripted rig: its 3 ms timeout, doubling
#: from the second retry, up to its max_gap (50 ms) less a period (10 ms)
WAITS = (0.003, 0.003, 0.006, 0.012, 0.016)
ATTEMPTS = len(WAITS)
LATE = (b"",) * ATTEMPTS  # no reply to any attempt


def test_the_scripted_rig_waits_for_a_reply_up_to_its_max_gap_less_a_period(opened: Rig) -> None:
    assert opened.board.reply_waits == pytest.approx(WAITS)


def test_the_retried_exchange_is_the_documented_one() -> None:
    assert exchange(4, MOVED) == ex("exchange-watchdog-request")


def test_a_late_reply_is_dropped_and_the_exchange_sent_again(opened: Rig) -> None:
    board = moved(opened)
    # the reply to seq 4 comes only after the host gave up on it, ahead of seq 5's
    add(opened, (exchange(4, MOVED), b""), (exchange(5, MOVED), GOOD + good(5, OTHER_AI)))
    assert board.read_inputs() == pytest.approx(tuple(avr_volts(c) for c in OTHER_AI))
    assert board.counts.late_replies == 1
    opened.port.assert_done()


def test_a_write_whose_reply_is_late_is_sent_again_with_the_same_codes(opened: Rig) -> None:
    add(opened, (exchange(3, MOVED), b""), (exchange(4, MOVED), good(3) + good(4)))
    before = opened.time.t
    opened.board.write_outputs(2.5, -2.5)
    assert opened.board.counts.late_replies == 1
    assert opened.time.t - before == pytest.approx(0.003)  # one timeout waited out
    opened.port.assert_done()


def test_a_corrupted_reply_is_retried_and_the_next_one_read(opened: Rig) -> None:
    board = moved(opened)
    add(opened, (exchange(4, MOVED), corrupt(GOOD, 8)), (exchange(5, MOVED), good(5)))
    assert board.read_inputs() == pytest.approx(tuple(avr_volts(c) for c in SOME_AI))
    assert board.counts.late_replies == 1


def test_replies_corrupted_every_time_fail_their_crc_and_time_out(opened: Rig) -> None:
    error = failing_read(opened, *(corrupt(good(4 + k), 8) for k in range(ATTEMPTS)))
    assert isinstance(error, BoardTimeoutError)
    assert "1 bad CRCs" in str(error) and "outputs zeroed" in str(error)
    assert f"seq {3 + ATTEMPTS}" in str(error)  # the last attempt is named


def test_a_dropped_byte_every_time_never_completes_the_reply(opened: Rig) -> None:
    cut = [good(4 + k)[:9] + good(4 + k)[10:] for k in range(ATTEMPTS)]
    error = failing_read(opened, *cut)
    assert isinstance(error, BoardTimeoutError)
    assert "19 bytes discarded" in str(error) and "outputs zeroed" in str(error)


def test_a_silent_device_times_out_after_every_attempt(opened: Rig) -> None:
    board = moved(opened)
    add(opened, *((exchange(4 + k, MOVED), b"") for k in range(ATTEMPTS)))
    add(opened, (zero(4 + ATTEMPTS), zero_reply(4 + ATTEMPTS)))
    before = opened.time.t
    with pytest.raises(BoardTimeoutError, match="no reply to EXCHANGE") as raised:
        board.read_inputs()
    assert "0 bytes discarded" in str(raised.value)
    # every attempt's wait, then the ZERO's round trip (instant here)
    assert opened.time.t - before == pytest.approx(sum(WAITS))
    assert f"the last of {ATTEMPTS} attempts, 40.0 ms in all" in str(raised.value)
    assert board.counts.late_replies == ATTEMPTS - 1


def test_a_dead_device_says_zeroing_failed_too(opened: Rig) -> None:
    before = opened.time.t
    error = failing_read(opened, *LATE, zero_ok=False)
    assert isinstance(error, BoardTimeoutError)
    assert "zeroing the outputs failed too" in str(error)
    # the EXCHANGE's attempts, then each ZERO's: every one waits out its whole budget
    assert opened.time.t - before == pytest.approx((1 + ZERO_ATTEMPTS) * sum(WAITS))


def test_a_zero_whose_reply_is_late_is_sent_again(opened: Rig) -> None:
    add(opened, (zero(3), b""), (zero(4), zero_reply(3) + zero_reply(4)))
    opened.board.zero()
    assert opened.board.counts.late_replies == 1
    opened.port.assert_done()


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
    last = 3 + ATTEMPTS
    add(opened, *((exchange(4 + k, MOVED), b"") for k in range(ATTEMPTS - 1)))
    add(
        opened,
        (exchange(last, MOVED), b""),
        (zero(last + 1), good(last)),  # the reply to the last attempt arrives only now
        (zero(last + 2), zero_reply(last + 2)),
    )
    with pytest.raises(BoardTimeoutError, match="outputs zeroed"):
        board.read_inputs()
    opened.port.assert_done()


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
