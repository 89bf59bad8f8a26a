"""Watchdog pings: due every interval from the control thread, one per board read at most."""

from __future__ import annotations

import pytest

from prctl.clock import VirtualClock
from prctl.config import load_rig
from prctl.service.systemd import Notifier
from prctl.service.watchdog import Pinger, WatchedBoard
from tests.unit.fakeboard import FakeBoard

#: wall time: watchdog pings
pytestmark = pytest.mark.slow


class Recorder(Notifier):
    def __init__(self) -> None:
        super().__init__({})
        self.sent: list[str] = []

    def notify(self, *lines: str) -> None:
        self.sent.extend(lines)


def test_a_ping_at_once_then_one_per_interval() -> None:
    clock = VirtualClock()
    notifier = Recorder()
    ping = Pinger(notifier, 0.5, clock.now)
    times = []
    for step in range(31):  # 3 s in 0.1 s steps
        clock.sleep_until(step * 0.1)
        before = len(notifier.sent)
        ping()
        if len(notifier.sent) > before:
            times.append(round(clock.now(), 6))
    assert notifier.sent == ["WATCHDOG=1"] * 7
    assert times == [0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0]
    clock.sleep_until(3.2)
    assert ping.until_due() == pytest.approx(0.3)


def test_without_a_watchdog_nothing_is_due() -> None:
    notifier = Recorder()
    ping = Pinger(notifier, None)
    ping()
    assert ping.until_due() is None
    assert notifier.sent == []


def test_every_board_read_pings_when_due_and_nothing_else_does() -> None:
    rig = load_rig("prototype")
    clock = VirtualClock()
    fake = FakeBoard(rig, clock, lambda _t: (0.0, rig.geometry.xoa_home))
    notifier = Recorder()
    # due 45 ms after each ping: the read of every fifth 10 ms tick pings
    board = WatchedBoard(fake, Pinger(notifier, 0.045, clock.now))
    for k in range(100):  # 1 s of ticks
        clock.sleep_until(k * 0.01)
        board.read_inputs()
        board.write_outputs(0.1, 0.2)
    assert notifier.sent == ["WATCHDOG=1"] * 20
    assert fake.reads == 100 and len(fake.writes) == 100
    board.zero()
    board.close()
    assert fake.last == (0.0, 0.0) and fake.closed
    assert len(notifier.sent) == 20
