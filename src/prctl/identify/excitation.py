"""The identification experiment's excitation: D/A volts decided tick by tick from the joint.

A rig whose motors nobody measured may move three times faster, or break away at a third of
the volts, than its config says; an excitation planned from the config then leaves its
travel or never moves it. So nothing here is planned from the config's motors: each axis in
turn (the other at 0 V) plays four stretches, in the directions + − − + (so the joint visits
both sides of its start and comes back), each decided on the readings as it goes:

- a ramp that stops when break-away is seen (the joint moved `MOVED_COUNTS` from where it
  rested): the first from a few D/A steps up, growing `SEARCH_RATE` a tick (it finds the
  break-away anywhere in the D/A's range in two seconds); the later ones from half the
  break-away seen, growing `FINE_RATE` a tick (the shaft lets go at the tick that shows Ts);
  a ramp that reaches the D/A's limit without the joint moving is a motor stuck, unpowered
  or disconnected (`SafetyError`: the run stops there, outputs zeroed);
- holds at `HOLDS` times that break-away (running speeds joined by steps: the steady speeds
  give the friction and the damping, the steps' transients the inertia), each ended when
  the joint has used its share of the room to the travel limit it moves toward (measured
  from where the stretch started), or after `HOLD_MAX`;
- a ramp back to 0 V (the shaft slows and sticks) and a rest;
- a square wave about the spot it stopped at, reversing every few ticks (large speed steps
  with little travel: the inertia when the motor's time constant is a tick or two), ended
  early if it wanders;
- a rest, whose last readings are where the next stretch starts from.

The holds' levels above break-away adapt: a stretch whose holds used their
travel in less than `HOLD_TARGET` makes the next one's excess over break-away smaller. A
joint that goes past its whole share is brought to 0 V at once. The runner's safety stays
the backstop (travel, pot range, frozen pots where `must_move` says so).
"""

from __future__ import annotations

import math
from collections.abc import Generator
from dataclasses import dataclass, field
from typing import Literal

from prctl.config import RigConfig
from prctl.errors import ConfigError, SafetyError
from prctl.plan.planner import Pose
from prctl.runner.sensors import ai_lsb

Axis = Literal["theta", "xoa"]
AXES: tuple[Axis, ...] = ("theta", "xoa")
DIRECTIONS = (1.0, -1.0, -1.0, 1.0)

#: the joint has moved once it is this many A/D counts of its pot from where it rested
MOVED_COUNTS = 3.0
#: the first ramp's start, in D/A steps, and its growth a tick
SEARCH_START_STEPS = 8
SEARCH_RATE = 0.03
#: the later ramps: from this share of the break-away seen, growing this much a tick
FINE_START = 0.5
FINE_RATE = 0.005
#: at the D/A's limit this long without moving: stuck, unpowered or disconnected
STUCK_S = 0.3
#: hold levels (times the break-away seen) and the share of the stretch's room each may
#: have used by its end (cumulative)
HOLDS = ((1.6, 0.3), (3.5, 0.75), (1.0, 0.9))
HOLD_MAX = 0.8  # s
#: the holds look this far ahead at the joint's speed (it coasts once the volts drop)
LOOKAHEAD = 0.1  # s
#: a hold that used its travel sooner than this makes the next stretch's levels lower
HOLD_TARGET = 0.4  # s
#: the smallest factor the levels' excess over break-away is cut to, and the largest it
#: is raised to when the holds used less than `SLOW_SHARE` of the room in their time
LEAST_DRIVE = 0.2
MOST_DRIVE = 3.0
SLOW_SHARE = 0.5
RAMP_DOWN = 0.6  # s, from the last hold to 0 V
REST = 0.5  # s at 0 V after the holds and after the square
#: rest readings averaged for where the next stretch starts
REST_TICKS = 20
#: the square wave's level (times the break-away seen), its half period and how many periods
SQUARE = (2.4, 0.06, 6)
#: the square may wander this share of the stretch's room from where it began
SQUARE_SHARE = 0.5
#: the joint may use this share of the room between it and the travel limit it moves toward
TRAVEL_SHARE = 0.4
#: the start must leave each joint this many pot counts of room on either side
MIN_ROOM_COUNTS = 50.0
#: past this many times the break-away seen for a quarter second, a shaft moves
MUST_MOVE = 2.0


@dataclass
class Stretch:
    """One stretch as played: ticks [start, stop) of the run, what its ramp saw, its holds."""

    axis: Axis
    direction: float
    start: int
    stop: int = 0
    ramp_stop: int = 0
    square_start: int = 0
    #: the D/A volts (magnitude) at which the ramp saw the joint move
    breakaway_dac: float = 0.0
    holds_dac: list[float] = field(default_factory=list)
    #: per hold: "travel" (its share of the room used) or "time" (HOLD_MAX)
    holds_ended: list[str] = field(default_factory=list)
    holds_s: list[float] = field(default_factory=list)


def count(rig: RigConfig, axis: Axis) -> float:
    """One A/D count of the axis's pot, in joint units."""
    return ai_lsb(rig) * abs(float(getattr(rig, axis).sensor_gain))


def check_room(rig: RigConfig, start: Pose, axes: tuple[Axis, ...]) -> None:
    """Refuse (ConfigError, nothing moved) a start too near a travel limit to excite."""
    for axis in axes:
        low, high = getattr(rig, axis).travel
        here = getattr(start, axis)
        room = min(here - low, high - here)
        need = MIN_ROOM_COUNTS * count(rig, axis) / TRAVEL_SHARE
        if room < need:
            unit = "rad" if axis == "theta" else "m"
            raise ConfigError(
                f"{axis} = {here:.4g} {unit} is too near its travel [{low:.4g}, {high:.4g}] "
                f"{unit} for the experiment, which needs {need:.3g} {unit} of room on both "
                "sides; move the joint toward the middle of its travel",
                key=f"{axis}.travel",
            )


#: what an axis's excitation yields each tick (its D/A volts) and is sent (its joint)
Play = Generator[float, float, None]


class AxisExcitation:
    """One axis's four stretches, as a generator: sent the joint each tick, it yields the
    D/A volts for that tick. `stretches` grows as they are played; `tick` is the run's."""

    def __init__(self, rig: RigConfig, axis: Axis, tick: list[int]) -> None:
        self.axis = axis
        self.period = rig.control.period
        self.low, self.high = getattr(rig, axis).travel
        ao_low, ao_high = rig.daq.ao_range
        self.limit = min(-ao_low, ao_high)
        self.step = (ao_high - ao_low) / 2**rig.daq.ao_bits
        self.count = count(rig, axis)
        self.tick = tick
        self.stretches: list[Stretch] = []
        #: the factor on the levels' excess over break-away (adapted stretch by stretch)
        self.drive = 1.0
        #: the largest break-away seen so far (D/A volts), and the last command's magnitude
        self.breakaway = 0.0
        self.level = 0.0
        self.driven_ticks = 0

    def _ticks(self, seconds: float) -> int:
        return max(round(seconds / self.period), 1)

    def _out(self, volts: float) -> float:
        """Book-keep the command for `must_move` and return it, within the D/A's range."""
        volts = max(-self.limit, min(self.limit, volts))
        self.level = abs(volts)
        beyond = self.breakaway > 0.0 and self.level >= MUST_MOVE * self.breakaway
        self.driven_ticks = self.driven_ticks + 1 if beyond else 0
        return volts

    def play(self, start: float) -> Play:
        """The generator; `start`: where the joint rests (the run's measured start pose)."""
        p = yield 0.0
        origin = start
        for direction in DIRECTIONS:
            p, origin = yield from self._stretch(p, origin, direction)

    def _stretch(
        self, p: float, origin: float, direction: float
    ) -> Generator[float, float, tuple[float, float]]:
        """One stretch from `origin` (where the joint rests); returns the last reading and
        where the joint rests after it."""
        stretch = Stretch(self.axis, direction, self.tick[0])
        self.stretches.append(stretch)
        room = TRAVEL_SHARE * (self.high - p if direction > 0 else p - self.low)

        #: the last three ticks' readings, by tick (asked twice in a tick, it reads once)
        recent: dict[int, float] = {}

        def used(at: float) -> float:
            """The room used, and what the joint's present speed would add in LOOKAHEAD:
            a fast joint does not stop the tick its command drops."""
            recent[self.tick[0]] = at
            for old in [k for k in recent if k <= self.tick[0] - 3]:
                del recent[old]
            first = recent[min(recent)]
            ticks = max(self.tick[0] - min(recent), 1)
            speed = direction * (at - first) / (ticks * self.period)
            return direction * (at - origin) + max(speed, 0.0) * LOOKAHEAD

        p = yield from self._ramp(p, direction, origin, stretch)
        base = stretch.breakaway_dac
        quick = []
        last = 0.0
        farthest = p
        for factor, share in HOLDS:
            volts = direction * min(base * (1.0 + (factor - 1.0) * self.drive), self.limit)
            stretch.holds_dac.append(abs(volts))
            ticks = 0
            while used(p) < share * room and ticks < self._ticks(HOLD_MAX):
                p = yield self._out(volts)
                farthest = p if direction * (p - farthest) > 0 else farthest
                ticks += 1
            ended = "time" if ticks >= self._ticks(HOLD_MAX) else "travel"
            stretch.holds_ended.append(ended)
            stretch.holds_s.append(ticks * self.period)
            if ended == "travel" and factor > 1.0:
                quick.append(ticks * self.period)
            last = volts
        down = self._ticks(RAMP_DOWN)
        for i in range(down):
            if used(p) >= room:
                break  # past its share: 0 V now
            p = yield self._out(last * (1.0 - (i + 1) / down))
        p = yield from self._rest(p, [])
        level, half, periods = SQUARE
        square = min(base * level, self.limit)
        centre = p
        stretch.square_start = self.tick[0]
        half_ticks = self._ticks(half)
        for i in range(2 * half_ticks * periods):
            if abs(p - centre) >= SQUARE_SHARE * room:
                break
            sign = 1.0 if (i // half_ticks) % 2 == 0 else -1.0
            p = yield self._out(direction * sign * square)
        rests: list[float] = []
        p = yield from self._rest(p, rests)
        stretch.stop = self.tick[0]
        if quick:
            self.drive = max(LEAST_DRIVE, self.drive * min(1.0, min(quick) / HOLD_TARGET))
        elif (furthest := direction * (farthest - origin)) < SLOW_SHARE * room:
            # every hold ran its time and the joint hardly moved: more speed next time
            gain = SLOW_SHARE * room / max(furthest, self.count)
            self.drive = min(MOST_DRIVE, self.drive * min(gain, 2.0))
        return p, sum(rests[-REST_TICKS:]) / len(rests[-REST_TICKS:])

    def _ramp(
        self, p: float, direction: float, origin: float, stretch: Stretch
    ) -> Generator[float, float, float]:
        """Up until the joint moves; returns the reading that showed it."""
        if self.breakaway > 0.0:
            level, rate = FINE_START * self.breakaway, FINE_RATE
        else:
            level, rate = SEARCH_START_STEPS * self.step, SEARCH_RATE
        at_limit = 0
        while direction * (p - origin) < MOVED_COUNTS * self.count:
            if level >= self.limit:
                at_limit += 1
                if at_limit > self._ticks(STUCK_S):
                    raise SafetyError(
                        f"{self.axis} did not move with its D/A at {direction * self.limit:+.2f} V "
                        "(the D/A's limit): its motor is stuck, unpowered or disconnected"
                    )
            p = yield self._out(direction * level)
            if level > 2.0 * self.breakaway > 0.0:
                rate = SEARCH_RATE  # far past what it took before: search again
            level = min(level * (1.0 + rate), self.limit)
        stretch.breakaway_dac = self.level
        stretch.ramp_stop = self.tick[0]
        self.breakaway = max(self.breakaway, self.level)
        return p

    def _rest(self, p: float, readings: list[float]) -> Generator[float, float, float]:
        for _ in range(self._ticks(REST)):
            p = yield self._out(0.0)
            readings.append(p)
        return p


def bound_ticks(rig: RigConfig, axes: tuple[Axis, ...]) -> int:
    """No run of the excitation on `axes` lasts longer than this many ticks."""
    ao_low, ao_high = rig.daq.ao_range
    step = (ao_high - ao_low) / 2**rig.daq.ao_bits
    period = rig.control.period
    search = math.log(min(-ao_low, ao_high) / (SEARCH_START_STEPS * step)) / math.log1p(SEARCH_RATE)
    fine = math.log(2.0 / FINE_START) / math.log1p(FINE_RATE)
    ramp = fine + search + STUCK_S / period + 2
    holds = len(HOLDS) * (HOLD_MAX / period + 1)
    rest = RAMP_DOWN / period + 2 * REST / period + 2 * SQUARE[1] * SQUARE[2] / period
    return int(len(axes) * len(DIRECTIONS) * (ramp + holds + rest + 10)) + 1
