"""Fixed-step Bogacki–Shampine RK3 with per-step stiction (docs/design.md §5).

MATLAB's rk23 at a fixed step, as the thesis ran it, written out for this state in
plain floats (a loop of a few thousand steps per simulated second: every attribute
lookup and temporary list shows). Stiction is decided once per step, not smoothed: a
stuck shaft holds w = 0 until the torque applied to it exceeds Ts (`release`); a
sliding shaft whose speed reaches or crosses zero during a step sticks, and is
re-checked at the next step. Within a step the friction's direction is fixed, so the
right-hand side stays smooth and RK3 keeps its order; a tanh-smoothed sign would let the
shaft creep below break-away at this step size.
"""

from __future__ import annotations

from prctl.plant.dynamics import Modes, Rates, Release, State


def integrate(
    rates: Rates,
    release: Release,
    gearing: tuple[float, float],
    h: float,
    n: int,
    state: State,
    modes: Modes,
    *,
    sticky: tuple[bool, bool],
    still_when_stuck: bool,
) -> tuple[State, Modes]:
    """`n` steps of size `h`.

    `sticky`: per axis, whether it has static friction to stick with (an axis without
    any, Ts = 0, slides through zero speed). `still_when_stuck`: nothing changes while
    both are stuck (no state but the shafts), so the remaining steps can be skipped.
    """
    sticky1, sticky2 = sticky
    half, three_quarters = 0.5 * h, 0.75 * h
    c1, c2, c3 = 2.0 / 9.0 * h, 1.0 / 3.0 * h, 4.0 / 9.0 * h
    # joint rates are w / gearing
    q1, q2 = 1.0 / gearing[0], 1.0 / gearing[1]
    th, x, w1, w2, i1, i2 = state
    d1, d2 = modes
    for _ in range(n):
        if not (d1 and d2):
            d1, d2 = release((th, x, w1, w2, i1, i2), (d1, d2))
            if still_when_stuck and not (d1 or d2):
                break
        # k1 at y, k2 at y + h/2 k1, k3 at y + 3h/4 k2
        a1, a2, b1, b2 = rates(th, w1, w2, i1, i2, d1, d2)
        w1_2, w2_2 = w1 + half * a1, w2 + half * a2
        a1_2, a2_2, b1_2, b2_2 = rates(
            th + half * q1 * w1, w1_2, w2_2, i1 + half * b1, i2 + half * b2, d1, d2
        )
        w1_3, w2_3 = w1 + three_quarters * a1_2, w2 + three_quarters * a2_2
        a1_3, a2_3, b1_3, b2_3 = rates(
            th + three_quarters * q1 * w1_2,
            w1_3,
            w2_3,
            i1 + three_quarters * b1_2,
            i2 + three_quarters * b2_2,
            d1,
            d2,
        )
        th += (c1 * w1 + c2 * w1_2 + c3 * w1_3) * q1
        x += (c1 * w2 + c2 * w2_2 + c3 * w2_3) * q2
        w1 += c1 * a1 + c2 * a1_2 + c3 * a1_3
        w2 += c1 * a2 + c2 * a2_2 + c3 * a2_3
        i1 += c1 * b1 + c2 * b1_2 + c3 * b1_3
        i2 += c1 * b2 + c2 * b2_2 + c3 * b2_3
        # A speed that reached or crossed zero sticks. Without static friction there is
        # no Coulomb either (Tc <= Ts), so the shaft just turns round.
        if d1 and w1 * d1 <= 0.0:
            if sticky1:
                d1 = w1 = 0.0
            else:
                d1 = -d1
        if d2 and w2 * d2 <= 0.0:
            if sticky2:
                d2 = w2 = 0.0
            else:
                d2 = -d2
    return (th, x, w1, w2, i1, i2), (d1, d2)
