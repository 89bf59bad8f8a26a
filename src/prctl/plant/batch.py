"""Many moves through the plant at once: its state as arrays over the moves (numpy).

A workspace map (`prctl map`) plays thousands of tables; one at a time the plain-float
plant (`prctl.plant.coupled`) takes tens of milliseconds a move, and numpy's per-call
cost would make it slower still. Here every quantity is an array over the moves, so one
numpy call advances them all; each move may have its own plant (a perturbed motor).

The physics and the arithmetic are those of `dynamics.make_rates`, `_make_release` and
`stepper.integrate`, operation for operation, so that a batched move lands where the
same move run alone lands (tests/unit/test_plant_batch.py holds them within 1e-9 of
travel): stiction is decided per move and per step exactly as there. Branches on a
move's modes become masks; where the single plant skips work (a stuck axis's friction,
the rest of a period once both shafts hold), the batch computes the same values or skips
only when every move may.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, fields
from typing import Any

import numpy as np
from numpy.typing import NDArray

from prctl.config import RigConfig
from prctl.plan.planner import Pose
from prctl.plant.coupled import DEFAULT_STEP, Plant
from prctl.plant.dynamics import Drives
from prctl.plant.electronics import Converter

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]


_count = np.count_nonzero


def _column(values: Sequence[float]) -> FloatArray:
    return np.asarray(values, dtype=np.float64)


def _taken(values: NDArray[Any] | None, moves: NDArray[np.intp]) -> NDArray[Any] | None:
    return None if values is None else values[moves]


@dataclass(frozen=True)
class _Axis:
    """One axis's constants over the moves, as `make_rates` derives them per plant."""

    gearing: FloatArray
    j: FloatArray  # inertia reflected to the shaft
    R: FloatArray
    Kb: FloatArray
    Kt: FloatArray
    L: FloatArray | None  # None: the current is algebraic on every move
    D: FloatArray
    damp: FloatArray  # Kt Kb / R + D
    Tc: FloatArray
    excess: FloatArray  # Ts - Tc
    Ts: FloatArray
    inv_ws: FloatArray
    supply: FloatArray
    sticky: BoolArray  # Ts > 0: the axis can stick

    def take(self, moves: NDArray[np.intp]) -> _Axis:
        taken: dict[str, Any] = {f.name: _taken(getattr(self, f.name), moves) for f in fields(self)}
        return _Axis(**taken)

    @classmethod
    def of(cls, drives: Sequence[Drives], which: str) -> _Axis:
        axes = [getattr(d, which) for d in drives]
        motors = [a.motor for a in axes]
        with_l = {m.L is not None for m in motors}
        if len(with_l) > 1:
            raise ValueError(f"the batch's {which} motors must all give L or all omit it")
        gearing = [a.gearing for a in axes]
        return cls(
            gearing=_column(gearing),
            j=_column([a.inertia / g**2 for a, g in zip(axes, gearing, strict=True)]),
            R=_column([m.R for m in motors]),
            Kb=_column([m.Kb for m in motors]),
            Kt=_column([m.Kt for m in motors]),
            L=_column([m.L for m in motors]) if with_l == {True} else None,
            D=_column([m.D for m in motors]),
            damp=_column([m.Kt * m.Kb / m.R + m.D for m in motors]),
            Tc=_column([m.Tc for m in motors]),
            excess=_column([m.Ts - m.Tc for m in motors]),
            Ts=_column([m.Ts for m in motors]),
            inv_ws=_column([1.0 / m.stribeck_velocity for m in motors]),
            supply=_column([m.supply for m in motors]),
            sticky=np.asarray([m.Ts > 0.0 for m in motors], dtype=np.bool_),
        )


@dataclass(frozen=True)
class _Moves:
    """The constants of every move's plant, one element a move."""

    t: _Axis
    x: _Axis
    coupling: FloatArray  # C, kg m
    k_sin: FloatArray  # C / (g1 g2): times sin(theta), the shafts' coupling
    k_cos: FloatArray  # C / (g1² g2): times cos(theta) w1², the centripetal term
    q1: FloatArray  # 1 / gearing: joint rate per shaft speed
    q2: FloatArray
    jj: FloatArray  # j1 j2

    @classmethod
    def of(cls, drives: Sequence[Drives]) -> _Moves:
        t, x = _Axis.of(drives, "theta"), _Axis.of(drives, "xoa")
        coupling = _column([d.coupling for d in drives])
        g1, g2 = t.gearing, x.gearing
        return cls(
            t=t,
            x=x,
            coupling=coupling,
            k_sin=coupling / (g1 * g2),
            k_cos=coupling / (g1 * g1 * g2),
            q1=1.0 / g1,
            q2=1.0 / g2,
            jj=t.j * x.j,
        )

    def take(self, moves: NDArray[np.intp]) -> _Moves:
        return _Moves(
            self.t.take(moves),
            self.x.take(moves),
            *(getattr(self, f.name)[moves] for f in fields(self)[2:]),
        )


@dataclass
class _State:
    """The moves' state: joints, shaft speeds, currents (states only with L), modes."""

    th: FloatArray
    xo: FloatArray
    w1: FloatArray
    w2: FloatArray
    i1: FloatArray
    i2: FloatArray
    #: per axis: 0 while stuck, else the direction of sliding
    d1: FloatArray
    d2: FloatArray

    def take(self, moves: NDArray[np.intp]) -> _State:
        return _State(*(getattr(self, f.name)[moves] for f in fields(self)))

    def put(self, moves: NDArray[np.intp], part: _State) -> None:
        for f in fields(self):
            getattr(self, f.name)[moves] = getattr(part, f.name)


class BatchPlant:
    """`len(plants)` rigs' physics, advanced a control period at a time.

    `plants[m]` is the plant of move m and `starts[m]` its start pose; all share the
    rig's control period and DAQ (they differ in their motors, or not at all). Joints in
    SI, motor speeds in rad/s at the shaft, as `Plant`.
    """

    def __init__(
        self, plants: Sequence[RigConfig], starts: Sequence[Pose], *, step: float = DEFAULT_STEP
    ) -> None:
        if len(plants) != len(starts) or not plants:
            raise ValueError(f"{len(plants)} plants for {len(starts)} start poses")
        # Plant checks each motor against its step (a too short L/R is a ConfigError)
        checked: dict[int, tuple[Plant, Drives]] = {}
        for p in plants:
            if id(p) not in checked:
                if p.daq != plants[0].daq or p.control.period != plants[0].control.period:
                    raise ValueError("the batch's plants must share one DAQ and control period")
                checked[id(p)] = (Plant(p, starts[0], step=step), Drives.of(p))
        first = checked[id(plants[0])][0]
        self.steps_per_period = first.steps_per_period
        self.step = first.step
        self.size = n = len(plants)
        self._gain = plants[0].daq.amp_gain
        self._moves = moves = _Moves.of([checked[id(p)][1] for p in plants])
        # with no winding current to evolve, a move whose shafts both hold is still
        self._algebraic = moves.t.L is None and moves.x.L is None
        self._state = _State(
            th=_column([s.theta for s in starts]),
            xo=_column([s.xoa for s in starts]),
            w1=np.zeros(n),
            w2=np.zeros(n),
            i1=np.zeros(n),
            i2=np.zeros(n),
            # an axis without static friction never sticks: it starts (and stays) sliding
            d1=np.where(moves.t.sticky, 0.0, 1.0),
            d2=np.where(moves.x.sticky, 0.0, 1.0),
        )

    @property
    def theta(self) -> FloatArray:
        return self._state.th

    @property
    def xoa(self) -> FloatArray:
        return self._state.xo

    @property
    def stuck_theta(self) -> BoolArray:
        stuck: BoolArray = self._state.d1 == 0.0
        return stuck

    @property
    def stuck_xoa(self) -> BoolArray:
        stuck: BoolArray = self._state.d2 == 0.0
        return stuck

    def motor_volts(
        self, dac_theta: FloatArray, dac_xoa: FloatArray
    ) -> tuple[FloatArray, FloatArray]:
        """Both motors' terminal volts for D/A volts (one row a move: (moves,) or (moves,
        ticks)), through the amplifier (`electronics.amplifier`: the gain, clipped at each
        plant's supply)."""
        shape = (self.size,) + (1,) * (dac_theta.ndim - 1)
        gain = self._gain
        st, sx = self._moves.t.supply.reshape(shape), self._moves.x.supply.reshape(shape)
        return (
            np.minimum(np.maximum(gain * dac_theta, -st), st),
            np.minimum(np.maximum(gain * dac_xoa, -sx), sx),
        )

    def advance(self, v_theta: FloatArray, v_xoa: FloatArray) -> None:
        """One control period with each move's terminal voltages held.

        Without winding currents, a move whose shafts both still hold after the period's
        first break-away check does not change during it (`integrate` stops there): the
        period is integrated for the other moves only.
        """
        moves, state = self._moves, self._state
        if self._algebraic and _count(state.d1) + _count(state.d2) < 2 * self.size:
            sn, cs = np.sin(state.th), np.cos(state.th)
            torques = _make_torques(moves, v_theta, v_xoa)
            state.d1, state.d2 = _release(moves, torques, v_theta, v_xoa, sn, cs, state)
            changing = np.flatnonzero((state.d1 != 0.0) | (state.d2 != 0.0))
            if changing.size == 0:
                return
            if changing.size < self.size:
                part = state.take(changing)
                _integrate(
                    moves.take(changing),
                    v_theta[changing],
                    v_xoa[changing],
                    part,
                    self.step,
                    self.steps_per_period,
                    self._algebraic,
                )
                state.put(changing, part)
                return
        _integrate(moves, v_theta, v_xoa, state, self.step, self.steps_per_period, self._algebraic)


def _integrate(
    p: _Moves,
    v1: FloatArray,
    v2: FloatArray,
    state: _State,
    h: float,
    n: int,
    still_when_stuck: bool,
) -> None:
    """`stepper.integrate` over the moves: `n` steps of `h`, `state` updated in place."""
    t, x = p.t, p.x
    half, three_quarters = 0.5 * h, 0.75 * h
    c1, c2, c3 = 2.0 / 9.0 * h, 1.0 / 3.0 * h, 4.0 / 9.0 * h
    q1, q2 = p.q1, p.q2
    hq1, tq1 = half * q1, three_quarters * q1
    torques = _make_torques(p, v1, v2)
    sin, cos = np.sin, np.cos
    th, xo, w1, w2, i1, i2 = state.th, state.xo, state.w1, state.w2, state.i1, state.i2
    d1, d2 = state.d1, state.d2
    for _ in range(n):
        s1, s2 = d1 != 0.0, d2 != 0.0
        sn, cs = sin(th), cos(th)
        both: BoolArray | None = None  # None: every move slides on both axes
        if _count(s1) + _count(s2) < 2 * s1.size:
            d1, d2 = _release(p, torques, v1, v2, sn, cs, _State(th, xo, w1, w2, i1, i2, d1, d2))
            s1, s2 = d1 != 0.0, d2 != 0.0
            if still_when_stuck and not (_count(s1) or _count(s2)):
                break  # every shaft holds and nothing else evolves: the period is over
            both = s1 & s2
        m1, m2 = (None, None) if both is None else (s1, s2)
        # k1 at y, k2 at y + h/2 k1, k3 at y + 3h/4 k2
        t1, t2, b1, b2 = torques(w1, w2, i1, i2, d1, d2, m1, m2)
        a1, a2 = _coupled(p, sn, cs, w1, t1, t2, d1, d2, both)
        w1_2, w2_2 = w1 + half * a1, w2 + half * a2
        th_2 = th + hq1 * w1
        t1, t2, b1_2, b2_2 = torques(w1_2, w2_2, i1 + half * b1, i2 + half * b2, d1, d2, m1, m2)
        a1_2, a2_2 = _coupled(p, sin(th_2), cos(th_2), w1_2, t1, t2, d1, d2, both)
        w1_3, w2_3 = w1 + three_quarters * a1_2, w2 + three_quarters * a2_2
        th_3 = th + tq1 * w1_2
        t1, t2, b1_3, b2_3 = torques(
            w1_3, w2_3, i1 + three_quarters * b1_2, i2 + three_quarters * b2_2, d1, d2, m1, m2
        )
        a1_3, a2_3 = _coupled(p, sin(th_3), cos(th_3), w1_3, t1, t2, d1, d2, both)
        th = th + (c1 * w1 + c2 * w1_2 + c3 * w1_3) * q1
        xo = xo + (c1 * w2 + c2 * w2_2 + c3 * w2_3) * q2
        w1 = w1 + (c1 * a1 + c2 * a1_2 + c3 * a1_3)
        w2 = w2 + (c1 * a2 + c2 * a2_2 + c3 * a2_3)
        if t.L is not None:
            i1 = i1 + (c1 * b1 + c2 * b1_2 + c3 * b1_3)
        if x.L is not None:
            i2 = i2 + (c1 * b2 + c2 * b2_2 + c3 * b2_3)
        # a speed that reached or crossed zero sticks (or turns round without Ts)
        w1, d1 = _stick(w1, d1, m1, t.sticky)
        w2, d2 = _stick(w2, d2, m2, x.sticky)
    state.th, state.xo, state.w1, state.w2, state.i1, state.i2 = th, xo, w1, w2, i1, i2
    state.d1, state.d2 = d1, d2


#: (w1, w2, i1, i2, d1, d2, sliding1, sliding2) -> (T1, T2, di1, di2) at the shafts
_Torques = Callable[
    [
        FloatArray,
        FloatArray,
        FloatArray,
        FloatArray,
        FloatArray,
        FloatArray,
        BoolArray | None,
        BoolArray | None,
    ],
    tuple[FloatArray, FloatArray, FloatArray | float, FloatArray | float],
]


def _make_torques(p: _Moves, v1: FloatArray, v2: FloatArray) -> _Torques:
    """Each shaft's torque, friction included, and its current's rate, with the voltages
    held: `make_rates` up to the coupling (`sliding` None: every move's axis slides)."""
    t, x = p.t, p.x
    drive1 = t.Kt * v1 / t.R - 0.0  # as make_rates binds them (no external load)
    drive2 = x.Kt * v2 / x.R - 0.0
    L1, L2 = t.L, x.L

    def torques(
        w1: FloatArray,
        w2: FloatArray,
        i1: FloatArray,
        i2: FloatArray,
        d1: FloatArray,
        d2: FloatArray,
        s1: BoolArray | None,
        s2: BoolArray | None,
    ) -> tuple[FloatArray, FloatArray, FloatArray | float, FloatArray | float]:
        di1: FloatArray | float
        di2: FloatArray | float
        if L1 is None:
            t1, di1 = drive1 - t.damp * w1, 0.0
        else:
            t1, di1 = t.Kt * i1 - t.D * w1 - 0.0, (v1 - t.R * i1 - t.Kb * w1) / L1
        if L2 is None:
            t2, di2 = drive2 - x.damp * w2, 0.0
        else:
            t2, di2 = x.Kt * i2 - x.D * w2 - 0.0, (v2 - x.R * i2 - x.Kb * w2) / L2
        # a stuck axis (d = 0) subtracts a zero
        return t1 - d1 * _friction(w1, s1, t), t2 - d2 * _friction(w2, s2, x), di1, di2

    return torques


def _coupled(
    p: _Moves,
    sn: FloatArray,
    cs: FloatArray,
    w1: FloatArray,
    t1: FloatArray,
    t2: FloatArray,
    d1: FloatArray,
    d2: FloatArray,
    both: BoolArray | None,
) -> tuple[FloatArray, FloatArray]:
    """The shafts' accelerations: the coupled 2x2 system where both slide, each axis alone
    where the other is stuck (`make_rates`'s branches; `both` None: all slide)."""
    j1, j2 = p.t.j, p.x.j
    k = p.k_sin * sn
    t2c = t2 + p.k_cos * cs * w1 * w1  # centripetal
    det = p.jj - k * k
    dw1 = (t1 * j2 + k * t2c) / det
    dw2 = (j1 * t2c + k * t1) / det
    if both is None:
        return dw1, dw2
    return (
        np.where(both, dw1, np.where(d1 != 0.0, t1 / j1, 0.0)),
        np.where(both, dw2, np.where(d2 != 0.0, t2 / j2, 0.0)),
    )


def _release(
    p: _Moves,
    torques: _Torques,
    v1: FloatArray,
    v2: FloatArray,
    sn: FloatArray,
    cs: FloatArray,
    state: _State,
) -> tuple[FloatArray, FloatArray]:
    """`_make_release` over the moves: a stuck axis slides where the torque its stiction
    must hold exceeds Ts, checked once more after a release. Only moves with a stuck axis
    can change, so the accelerations are `make_rates`'s one-axis branches; a second pass
    changes nothing where the first released nothing, so it runs for all moves or none."""
    t, x = p.t, p.x
    w1, w2, i1, i2, d1, d2 = state.w1, state.w2, state.i1, state.i2, state.d1, state.d2
    # the link's terms depend on the state alone
    c_sin = p.coupling * sn
    theta_v = w1 / t.gearing
    centripetal = p.coupling * cs * theta_v * theta_v
    em1 = t.Kt * (i1 if t.L is not None else (v1 - t.Kb * w1) / t.R)
    em2 = x.Kt * (i2 if x.L is not None else (v2 - x.Kb * w2) / x.R)
    for _ in range(2):
        s1, s2 = d1 != 0.0, d2 != 0.0
        t1, t2, _, _ = torques(w1, w2, i1, i2, d1, d2, s1, s2)
        dw1 = np.where(s1, t1 / t.j, 0.0)
        dw2 = np.where(s2, t2 / x.j, 0.0)
        held1 = em1 - (0.0 - c_sin * dw2 / x.gearing) / t.gearing
        held2 = em2 - (0.0 - centripetal - c_sin * dw1 / t.gearing) / x.gearing
        free1 = ~s1 & (np.abs(held1) > t.Ts)
        free2 = ~s2 & (np.abs(held2) > x.Ts)
        if not (_count(free1) or _count(free2)):
            break
        d1 = np.where(free1, np.where(held1 > 0.0, 1.0, -1.0), d1)
        d2 = np.where(free2, np.where(held2 > 0.0, 1.0, -1.0), d2)
    return d1, d2


def _friction(w: FloatArray, sliding: BoolArray | None, axis: _Axis) -> FloatArray:
    """Tc + (Ts - Tc) exp(-(w/w_s)²), the excess dropped where it is below rounding
    (|w| > 6.3 w_s, as `make_rates`): on every sliding move during most of a move."""
    r = w * axis.inv_ws
    r = r * r
    slow = r < 40.0
    if not _count(slow if sliding is None else slow & sliding):
        return axis.Tc
    friction: FloatArray = np.where(slow, axis.Tc + axis.excess * np.exp(-r), axis.Tc)
    return friction


def _stick(
    w: FloatArray, d: FloatArray, sliding: BoolArray | None, sticky: BoolArray
) -> tuple[FloatArray, FloatArray]:
    """A sliding shaft whose speed reached or crossed zero sticks, or turns round without
    static friction (`sliding` None: every move's shaft was sliding this step)."""
    crossed = w * d <= 0.0
    if sliding is not None:
        crossed &= sliding
    if not _count(crossed):
        return w, d
    stuck = crossed & sticky
    return np.where(stuck, 0.0, w), np.where(stuck, 0.0, np.where(crossed, -d, d))


@dataclass(frozen=True)
class BatchRun:
    """Joints at the start of each tick and the final state: (moves, ticks + 1)."""

    theta: FloatArray
    xoa: FloatArray


def play_dac(
    plants: Sequence[RigConfig],
    starts: Sequence[Pose],
    dac_theta: FloatArray,
    dac_xoa: FloatArray,
    *,
    settle_ticks: int = 0,
    step: float = DEFAULT_STEP,
) -> BatchRun:
    """`playback.simulate_dac` for many moves: D/A volts (moves, ticks), one row a move,
    through the D/A and the amplifier, then `settle_ticks` periods at 0 V."""
    if dac_theta.shape != dac_xoa.shape or dac_theta.ndim != 2:
        raise ValueError(f"D/A tables of shapes {dac_theta.shape} and {dac_xoa.shape}")
    plant = BatchPlant(plants, starts, step=step)
    daq = plants[0].daq
    dac = Converter(*daq.ao_range, daq.ao_bits)
    volts_theta, volts_xoa = plant.motor_volts(
        dac.convert_array(dac_theta), dac.convert_array(dac_xoa)
    )
    moves, table_ticks = dac_theta.shape
    ticks = table_ticks + settle_ticks
    theta = np.empty((moves, ticks + 1))
    xoa = np.empty((moves, ticks + 1))
    zero = np.zeros(moves)
    for k in range(ticks):
        theta[:, k], xoa[:, k] = plant.theta, plant.xoa
        if k < table_ticks:
            plant.advance(volts_theta[:, k], volts_xoa[:, k])
        else:
            plant.advance(zero, zero)
    theta[:, ticks], xoa[:, ticks] = plant.theta, plant.xoa
    return BatchRun(theta=theta, xoa=xoa)
