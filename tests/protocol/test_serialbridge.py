"""The serial:// backend's exact byte exchanges, and every line fault it must catch.

The port is a scripted double (serial_port_double.py) that fails on any write other
than the one expected next and on bytes left over. The worked session of PROTOCOL.md
is the script wherever it fits (an ATmega328P bridge); other frames come from the
tests' own encoder. Volts are worked out here from PROTOCOL.md's scaling formula.
"""

from __future__ import annotations

import errno
from collections.abc import Callable, Iterator
from functools import partial
from pathlib import Path
from typing import Any

import pytest

from prctl.boards.registry import parse_board_url
from prctl.boards.serial.board import ZERO_ATTEMPTS, SerialBridgeBoard, connect, open_board
from prctl.boards.serial.link import HELLO_ATTEMPT_S, HELLO_BUDGET_S, Link
from prctl.boards.serial.options import parse_serial_options
from prctl.clock import VirtualClock
from prctl.config import RigConfig, load_rig, validate_rig
from prctl.errors import BoardError, BoardOpenError, BoardTimeoutError
from tests.protocol.serial_examples import ex, ref_frame
from tests.protocol.serial_port_double import ScriptedPort, VirtualTime

NAME = "serial:///dev/fake"
#: the URL of the scripted sessions: a given timeout, so no round-trip probes at open
GIVEN = NAME + "?timeout=3ms"
HELLO, EXCHANGE, ZERO, SET_WATCHDOG = 0x01, 0x02, 0x03, 0x04


def rig_with(**daq: Any) -> RigConfig:
    """The prototype rig with `[daq]` entries replaced (the AVR bridge has a 10-bit A/D)."""
    raw = load_rig("prototype").raw
    return validate_rig({**raw, "daq": {**raw["daq"], **daq}}, "test")


AVR_RIG = rig_with(ai_bits=10)


def avr_volts(code: int) -> float:
    """PROTOCOL.md: volts = min + code·(max − min)/(2**bits − 1), 10-bit, ±5.12 V."""
    return -5.12 + code * 10.24 / 1023


def exchange(seq: int, ao: tuple[int, int]) -> bytes:
    return ref_frame(seq, EXCHANGE, b"".join(c.to_bytes(2, "little") for c in ao))


def exchange_reply(seq: int, ai: tuple[int, ...], status: int = 0, t_us: int = 1000) -> bytes:
    payload = b"".join(c.to_bytes(2, "little") for c in ai) + t_us.to_bytes(4, "little")
    return ref_frame(seq, EXCHANGE | 0x80, payload + bytes((status,)))


def zero(seq: int) -> bytes:
    return ref_frame(seq, ZERO, b"")


def zero_reply(seq: int, status: int = 0) -> bytes:
    return ref_frame(seq, ZERO | 0x80, bytes((status,)))


def set_watchdog(seq: int, ms: int) -> bytes:
    return ref_frame(seq, SET_WATCHDOG, ms.to_bytes(2, "little"))


def set_watchdog_reply(seq: int, ms: int) -> bytes:
    return ref_frame(seq, SET_WATCHDOG | 0x80, ms.to_bytes(2, "little"))


#: Opening an ATmega328P bridge: HELLO, SET_WATCHDOG 50 ms, ZERO (seq 0..2).
OPEN: list[tuple[bytes, bytes]] = [
    (ex("hello-request"), ex("hello-reply")),
    (set_watchdog(1, 50), set_watchdog_reply(1, 50)),
    (ex("zero-request"), ex("zero-reply")),
]
AT_REST = (2048, 2048)
SOME_AI = (512, 634, 512, 430)


class Rig:
    """A board opened on a scripted port; `then` adds the steps after opening."""

    def __init__(
        self,
        script: list[tuple[bytes, bytes]],
        rig: RigConfig = AVR_RIG,
        url: str = GIVEN,
        port: Callable[[list[tuple[bytes, bytes]], VirtualTime], ScriptedPort] = ScriptedPort,
    ) -> None:
        self.time = VirtualTime()
        self.port = port(script, self.time)
        options = parse_serial_options(parse_board_url(url), rig)
        self.board = connect(Link(self.port, NAME, self.time.now), rig, options)


@pytest.fixture
def opened() -> Iterator[Rig]:
    rig = Rig(list(OPEN))
    yield rig
    rig.port.assert_done()


def add(rig: Rig, *steps: tuple[bytes, bytes]) -> None:
    rig.port._script.extend(steps)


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


# ---------------------------------------------------------------------------------
# Opening


def open_script(script: list[tuple[bytes, bytes]], rig: RigConfig = AVR_RIG) -> None:
    """Open on `script`, which must be played out exactly."""
    port = Rig(script, rig).port
    port.assert_done()


class SlowPort(ScriptedPort):
    """A scripted port whose every reply takes `latency_s` of virtual time to arrive."""

    def __init__(
        self, script: list[tuple[bytes, bytes]], time: VirtualTime, latency_s: float
    ) -> None:
        super().__init__(script, time)
        self.latency_s = latency_s

    def read(self, size: int = 1) -> bytes:
        if self.in_waiting:
            self._time.t += self.latency_s
        return super().read(size)


def probed_open() -> list[tuple[bytes, bytes]]:
    """Opening with the timeout measured: HELLO, five timed HELLOs, SET_WATCHDOG, ZERO."""
    avr = ex("hello-reply")[5:-2]
    probes = [(ref_frame(seq, HELLO, b""), ref_frame(seq, HELLO | 0x80, avr)) for seq in range(6)]
    return [*probes, (set_watchdog(6, 50), set_watchdog_reply(6, 50)), (zero(7), zero_reply(7))]


@pytest.mark.parametrize(
    ("latency_ms", "timeout_ms"),
    [(0.0, 2.0), (0.3, 2.0), (0.8, 3.2), (2.0, 4.0), (3.9, 4.0)],  # 4x, within [2, 4] ms
)
def test_without_timeout_the_reply_timeout_is_set_from_the_measured_round_trip(
    latency_ms: float, timeout_ms: float
) -> None:
    slow = partial(SlowPort, latency_s=latency_ms * 1e-3)
    opened = Rig(probed_open(), url=NAME, port=slow)
    opened.port.assert_done()
    info = opened.board.info
    assert info.reply_timeout_s == pytest.approx(timeout_ms * 1e-3)
    assert info.round_trip_s == pytest.approx(latency_ms * 1e-3)
    assert f"replies within {timeout_ms:.2f} ms" in info.describe()
    # and it is the timeout a silent device is given
    add(opened, (exchange(8, AT_REST), b""), (zero(9), zero_reply(9)))
    before = opened.time.t
    with pytest.raises(BoardTimeoutError, match=f"within {timeout_ms:.1f} ms"):
        opened.board.read_inputs()
    assert opened.time.t - before == pytest.approx(timeout_ms * 1e-3 + latency_ms * 1e-3)


class DescheduledPort(ScriptedPort):
    """The host gets the CPU back 5 ms after each reply began to arrive (3 ms timeout)."""

    def write(self, data: bytes, /) -> int:
        self.late = True
        return super().write(data)

    def read(self, size: int = 1) -> bytes:
        if self.late and self.in_waiting:
            self.late = False
            self._time.t += 0.005
            return super().read(1)
        return super().read(size)


def test_a_reply_the_port_holds_at_the_deadline_is_taken() -> None:
    opened = Rig(list(OPEN), url=GIVEN, port=DescheduledPort)
    add(opened, (exchange(3, AT_REST), exchange_reply(3, SOME_AI)))
    assert opened.board.read_inputs() == pytest.approx(tuple(avr_volts(c) for c in SOME_AI))
    opened.port.assert_done()


def test_a_link_too_slow_for_the_period_is_refused_at_open() -> None:
    script = probed_open()[:6]
    with pytest.raises(BoardOpenError, match=r"round trip is 4\.50 ms at best, more than the 4 ms"):
        Rig(script, url=NAME, port=partial(SlowPort, latency_s=0.0045))


def test_a_given_timeout_is_used_as_given(opened: Rig) -> None:
    info = opened.board.info
    assert (info.reply_timeout_s, info.round_trip_s) == (0.003, None)


def test_hello_is_retried_with_new_numbers_while_the_device_boots() -> None:
    avr = ex("hello-reply")[5:-2]
    open_script(
        [
            (ref_frame(0, HELLO, b""), b""),  # the bootloader is running
            (ref_frame(1, HELLO, b""), b"\x00\xff" + ex("hello-reply")),  # seq 0's, late
            (ref_frame(2, HELLO, b""), ref_frame(2, HELLO | 0x80, avr)),
            (set_watchdog(3, 50), set_watchdog_reply(3, 50)),
            (zero(4), zero_reply(4)),
        ]
    )


def test_a_device_that_never_answers_is_refused_after_the_budget() -> None:
    attempts = round(HELLO_BUDGET_S / HELLO_ATTEMPT_S)
    assert attempts == 15
    with pytest.raises(BoardOpenError, match=r"no valid HELLO reply in 3 s \(15 attempts"):
        open_script([(ref_frame(k, HELLO, b""), b"") for k in range(attempts)])


def test_a_coarser_ad_than_the_rig_says_is_refused() -> None:
    with pytest.raises(BoardOpenError, match=r"A/D has 10 bits.*daq.ai_bits"):
        open_script([(ex("hello-request"), ex("hello-reply"))], load_rig("prototype"))


def hello_reply(**fields: int) -> bytes:
    values = {"version": 1, "ai": 4, "ao": 2, "ai_bits": 12, "ao_bits": 12}
    values.update(fields)
    ranges = {"ai_lo": -5000, "ai_hi": 5000, "ao_lo": -5000, "ao_hi": 5000}
    ranges.update({k: v for k, v in fields.items() if k in ranges})
    payload = bytes((values["version"], values["ai"], values["ao"]))
    payload += bytes((values["ai_bits"], values["ao_bits"]))
    for key in ("ai_lo", "ai_hi", "ao_lo", "ao_hi"):
        payload += ranges[key].to_bytes(2, "little", signed=True)
    payload += (50).to_bytes(2, "little") + b"bench"
    return ref_frame(0, HELLO | 0x80, payload)


@pytest.mark.parametrize(
    ("fields", "why"),
    [
        ({"version": 2}, "protocol version 2"),
        ({"ai": 3}, "3 A/D and 2 D/A channels; the rig needs 4 and 2"),
        ({"ao_lo": 0}, r"D/A range \+0..\+5 V does not hold the rig's -5..\+5 V"),
        ({"ai_hi": 4000}, r"A/D range -5..\+4 V does not hold"),
        ({"ao_bits": 10}, r"D/A has 10 bits and the rig config says 12"),
    ],
)
def test_a_bridge_that_does_not_fit_is_refused(fields: dict[str, int], why: str) -> None:
    with pytest.raises(BoardOpenError, match=why):
        open_script([(ref_frame(0, HELLO, b""), hello_reply(**fields))], load_rig("prototype"))


def test_a_refused_watchdog_setting_is_an_open_error() -> None:
    with pytest.raises(BoardOpenError, match="device refused SET_WATCHDOG: BAD_VALUE"):
        open_script(
            [
                (ex("hello-request"), ex("hello-reply")),
                (set_watchdog(1, 50), ref_frame(1, 0xFF, bytes((0x04, SET_WATCHDOG)))),
            ]
        )


def test_a_missing_device_is_an_open_error_naming_it() -> None:
    with pytest.raises(BoardOpenError, match=r"no device /dev/no-such-bridge: plug"):
        open_board(parse_board_url("serial:///dev/no-such-bridge"), AVR_RIG, VirtualClock())


def test_a_file_that_is_not_a_serial_port_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "not-a-tty"
    path.write_bytes(b"")
    with pytest.raises(BoardOpenError, match=r"cannot open .* as a serial port"):
        open_board(parse_board_url(f"serial://{path}"), AVR_RIG, VirtualClock())


def test_no_permission_names_the_udev_rule(monkeypatch: pytest.MonkeyPatch) -> None:
    import serial

    def refuse(*_: object, **__: object) -> None:
        raise serial.SerialException(errno.EACCES, "could not open port: Permission denied")

    monkeypatch.setattr(serial, "serial_for_url", refuse)
    with pytest.raises(BoardOpenError, match=r"no permission .*60-prctl.rules.*group prctl"):
        open_board(parse_board_url("serial:///dev/ttyACM0"), AVR_RIG, VirtualClock())
