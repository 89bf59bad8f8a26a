"""The fixed-rate loop on a virtual clock: deadlines, lateness, overruns, skips, gaps, stops."""

from __future__ import annotations

import pytest

from prctl.clock import VirtualClock
from prctl.errors import SafetyError
from prctl.runner.loop import FixedRateLoop

PERIOD = 0.01
GAP = 0.05


class Recorder:
    """A tick that records its calls and can take (virtual) time."""

    def __init__(self, clock: VirtualClock, busy: dict[int, float] | None = None) -> None:
        self.clock = clock
        self.busy = busy or {}
        self.calls: list[tuple[int, float, float]] = []

    def __call__(self, k: int, t: float, lateness: float) -> None:
        self.calls.append((k, t, lateness))
        if k in self.busy:
            self.clock.sleep_until(self.clock.now() + self.busy[k])


def never() -> bool:
    return False


def test_every_tick_runs_on_its_deadline() -> None:
    clock = VirtualClock(start=5.0)
    tick = Recorder(clock)
    loop = FixedRateLoop(clock, PERIOD, 3, GAP)
    assert loop.run(20, tick, never)
    assert [k for k, _, _ in tick.calls] == list(range(20))
    assert [t for _, t, _ in tick.calls] == pytest.approx([k * PERIOD for k in range(20)])
    assert all(late == 0 for _, _, late in tick.calls)
    assert loop.t0 == pytest.approx(5.0 + PERIOD)
    assert (loop.ticks_run, loop.overruns, loop.skipped) == (20, 0, 0)


def test_a_stall_is_one_overrun_and_the_gone_periods_are_skipped() -> None:
    clock = VirtualClock()
    tick = Recorder(clock, busy={5: 0.0305})
    loop = FixedRateLoop(clock, PERIOD, 3, GAP)
    assert loop.run(20, tick, never)
    ks = [k for k, _, _ in tick.calls]
    # tick 5 ended at 80.5 ms: periods 6 and 7 are gone, 8 runs at once, 0.5 ms late
    # (not a burst of 6, 7 and 8)
    assert ks == [0, 1, 2, 3, 4, 5, *range(8, 20)]
    assert (loop.overruns, loop.skipped, loop.ticks_run) == (1, 2, 18)
    k8 = tick.calls[6]
    assert k8[1] == pytest.approx(0.0805) and k8[2] == pytest.approx(0.0005)


def test_a_short_overrun_runs_the_next_tick_late_without_skipping() -> None:
    clock = VirtualClock()
    tick = Recorder(clock, busy={3: 0.012})
    loop = FixedRateLoop(clock, PERIOD, 3, GAP)
    assert loop.run(10, tick, never)
    assert [k for k, _, _ in tick.calls] == list(range(10))
    assert tick.calls[4][2] == pytest.approx(0.002)
    assert (loop.overruns, loop.skipped) == (1, 0)


def test_overruns_in_a_row_stop_the_loop() -> None:
    clock = VirtualClock()
    tick = Recorder(clock, busy={k: 0.0105 for k in range(100)})
    loop = FixedRateLoop(clock, PERIOD, 3, GAP)
    with pytest.raises(SafetyError, match="3 overruns in a row"):
        loop.run(100, tick, never)
    assert loop.ticks_run == 3


def test_overruns_apart_are_survived() -> None:
    clock = VirtualClock()
    tick = Recorder(clock, busy={k: 0.0105 for k in range(0, 100, 2)})
    loop = FixedRateLoop(clock, PERIOD, 2, GAP)
    assert loop.run(100, tick, never)
    assert loop.overruns == 50


class OversleepingClock(VirtualClock):
    """Sleeps past the deadline once, as a process that lost the CPU."""

    def __init__(self, at_sleep: int, by: float) -> None:
        super().__init__()
        self.sleeps = 0
        self.at_sleep, self.by = at_sleep, by

    def sleep_until(self, t: float) -> None:
        self.sleeps += 1
        super().sleep_until(t + (self.by if self.sleeps == self.at_sleep else 0.0))


def test_a_wake_up_a_whole_period_late_is_skipped_and_counted() -> None:
    clock = OversleepingClock(at_sleep=4, by=0.015)
    tick = Recorder(clock)
    loop = FixedRateLoop(clock, PERIOD, 3, GAP)
    assert loop.run(10, tick, never)
    # tick 3 woke at 45 ms: period 3 is gone, period 4 runs at once, 5 ms late
    assert [k for k, _, _ in tick.calls] == [0, 1, 2, 4, 5, 6, 7, 8, 9]
    assert tick.calls[3][1:] == pytest.approx((0.045, 0.005))
    assert (loop.overruns, loop.skipped, loop.ticks_run) == (1, 1, 9)
    assert loop.lateness_max == pytest.approx(0.015)


def test_late_wake_ups_in_a_row_stop_the_loop() -> None:
    clock = VirtualClock()

    class Late(VirtualClock):
        def now(self) -> float:
            return clock.now()

        def sleep_until(self, t: float) -> None:
            clock.sleep_until(t + 0.011)

    tick = Recorder(clock)
    loop = FixedRateLoop(Late(), PERIOD, 3, GAP)
    with pytest.raises(SafetyError, match=r"3 overruns in a row .*started 11\.0 ms late"):
        loop.run(100, tick, never)


def test_no_tick_for_longer_than_the_gap_stops_the_loop_and_its_lateness_is_kept() -> None:
    clock = OversleepingClock(at_sleep=4, by=1.9909)
    tick = Recorder(clock)
    loop = FixedRateLoop(clock, PERIOD, 3, GAP)
    with pytest.raises(SafetyError, match=r"no tick ran for 2000\.9 ms .*control\.max_gap 50 ms"):
        loop.run(10, tick, never)
    assert loop.ticks_run == 3
    assert loop.lateness_max == pytest.approx(1.9909)


def test_a_gap_just_inside_the_limit_is_survived() -> None:
    # tick 3 due at 30 ms, woken at 69 ms: 49 ms after tick 2 started
    clock = OversleepingClock(at_sleep=4, by=0.039)
    tick = Recorder(clock)
    loop = FixedRateLoop(clock, PERIOD, 3, GAP)
    assert loop.run(10, tick, never)
    assert (loop.overruns, loop.skipped) == (1, 3)


def test_a_long_tick_is_a_gap_too() -> None:
    clock = VirtualClock()
    tick = Recorder(clock, busy={2: 0.06})
    loop = FixedRateLoop(clock, PERIOD, 3, GAP)
    with pytest.raises(SafetyError, match=r"no tick ran for 60\.0 ms"):
        loop.run(10, tick, never)


def test_late_but_within_a_period_is_measured() -> None:
    clock = OversleepingClock(at_sleep=4, by=0.004)
    tick = Recorder(clock)
    loop = FixedRateLoop(clock, PERIOD, 3, GAP)
    assert loop.run(10, tick, never)
    assert tick.calls[3][2] == pytest.approx(0.004)
    assert tick.calls[4][2] == 0.0


def test_a_stop_request_ends_at_a_tick_boundary() -> None:
    clock = VirtualClock()
    tick = Recorder(clock)
    loop = FixedRateLoop(clock, PERIOD, 3, GAP)
    assert not loop.run(100, tick, lambda: len(tick.calls) >= 7)
    assert loop.ticks_run == 7
