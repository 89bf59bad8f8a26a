"""Opening the serial:// backend: HELLO, the reply timeout, and what is refused.

The reply timeout measured from the round trip (or given in the URL), HELLO retried
while the device boots, and the bridges, devices and ports refused at open, on the
scripted port of serial_bridge_session.py.
"""

from __future__ import annotations

import errno
from functools import partial
from pathlib import Path

import pytest

from prctl.boards.registry import parse_board_url
from prctl.boards.serial.board import open_board, reply_waits
from prctl.boards.serial.link import HELLO_ATTEMPT_S, HELLO_BUDGET_S
from prctl.clock import VirtualClock
from prctl.config import RigConfig, load_rig
from prctl.errors import BoardOpenError, BoardTimeoutError
from tests.protocol.serial_bridge_session import (
    AT_REST,
    AVR_RIG,
    GIVEN,
    HELLO,
    NAME,
    OPEN,
    SET_WATCHDOG,
    SOME_AI,
    Rig,
    add,
    avr_volts,
    exchange,
    exchange_reply,
    set_watchdog,
    set_watchdog_reply,
    zero,
    zero_reply,
)
from tests.protocol.serial_examples import ex, ref_frame
from tests.protocol.serial_port_double import ScriptedPort, VirtualTime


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
    # and it is the timeout each attempt to reach a silent device is given
    attempts = len(opened.board.reply_waits)
    add(opened, *((exchange(8 + k, AT_REST), b"") for k in range(attempts)))
    add(opened, (zero(8 + attempts), zero_reply(8 + attempts)))
    before = opened.time.t
    with pytest.raises(
        BoardTimeoutError, match=f"first given the {timeout_ms:.1f} ms reply timeout"
    ):
        opened.board.read_inputs()
    # each attempt's wait, the first of them the timeout measured (0.040 s: max_gap less a
    # period), and the probe-like latency of the ZERO's reply
    assert opened.board.reply_waits[0] == pytest.approx(timeout_ms * 1e-3)
    waited = 0.040 + latency_ms * 1e-3
    assert opened.time.t - before == pytest.approx(waited)


@pytest.mark.parametrize(
    ("timeout_ms", "period_ms", "waits_ms"),
    [
        (2.0, 10.0, (2, 2, 4, 8, 16, 8)),  # up to max_gap (50 ms) less a period
        (4.0, 10.0, (4, 4, 8, 16, 8)),
        (4.0, 20.0, (4, 4, 8, 14)),
        (0.1, 10.0, (0.1, 0.1, 0.2, 0.4, 0.8, 1.6, 3.2, 6.4, 12.8)),  # 9: the late window + 1
        (40.0, 10.0, (40,)),  # a timeout as long as the budget: one attempt
        (1000.0, 10.0, (1000,)),
    ],
)
def test_a_late_exchange_is_sent_again_until_the_max_gap_less_a_period(
    timeout_ms: float, period_ms: float, waits_ms: tuple[float, ...]
) -> None:
    waits = reply_waits(timeout_ms * 1e-3, period_ms * 1e-3, 0.050)
    assert waits == pytest.approx(tuple(w * 1e-3 for w in waits_ms))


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
