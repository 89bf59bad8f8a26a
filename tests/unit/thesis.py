"""An independent scalar transcription of TRQJOHN.C / TRQ94MAT.M, in the thesis's units.

Inches, ounce-force inches and seconds, as the seed prints them, with no pint and no
numpy: the tests compare prctl's SI tables against this.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class ThesisMotor:
    J: float  # ozf*in*s^2
    R: float  # ohm
    Kt: float  # ozf*in/A
    Kb: float  # V*s/rad
    Fv: float  # ozf*in/(rad/s)
    Fc: float  # ozf*in
    Fs: float  # ozf*in
    gear: float  # motor rad per joint rad, or per inch (N/r) for the translation


@dataclass(frozen=True)
class ThesisRig:
    xc: float  # in
    link: float  # l, in
    theta: ThesisMotor
    xoa: ThesisMotor


# TRQJOHN.C (Appendix F)
PROTOTYPE = ThesisRig(
    xc=5.118,
    link=1.77165,
    theta=ThesisMotor(8.3711e-5, 23.25, 141.623 * 0.02, 0.02, 1.0e-5, 0.147, 0.22437, 420.3),
    xoa=ThesisMotor(
        8.3711e-5, 23.25, 141.623 * 0.0217, 0.0217, 1.0e-5, 0.237, 0.3319, 420.3 * 2.988235
    ),
)

# TRQ94MAT.M (Appendix E); N2 = 127.78 * 4.2333418 folds in 1/r
MODEL = ThesisRig(
    xc=17.6,
    link=6.9,
    theta=ThesisMotor(0.00039, 8.5, 5.6, 0.03953, 1.07927e-4, 0.56, 1.58111, 127.78 * 15),
    xoa=ThesisMotor(0.00039, 8.4, 5.6, 0.03953, 1.07927e-4, 0.5376, 1.4667, 127.78 * 4.2333418),
)


def thesis_table(
    rig: ThesisRig, x: float, y: float, thetal: float, xoal: float, tref: float = 3.6
) -> dict[str, list[float]]:
    """The C program's planner and inverse model, N + 1 samples (ending on the goal), with
    docs/design.md's decisions: 4 stiction samples per axis, each axis its own Tc."""
    dt = 0.01
    n = round(tref / dt)
    xc, link = rig.xc, rig.link
    xpo = xoal + link * math.cos(thetal) + x
    ypo = link * math.sin(thetal) + y
    delspx, delspy = xc - xpo, 0.0 - ypo
    pos1, pos2 = [], []
    for i in range(n + 1):
        tbar = i * dt / tref
        spbar = 3 * tbar * tbar - 2 * tbar**3
        xsp, ysp = xpo + spbar * delspx, ypo + spbar * delspy
        theta = math.asin((ysp - y) / link)
        pos1.append(theta)
        pos2.append(xsp - link * math.cos(theta) - x)
    out: dict[str, list[float]] = {"posth": pos1, "posx": pos2}
    for name, pos, m in (("th", pos1, rig.theta), ("x", pos2, rig.xoa)):
        vel = [0.0] + [(pos[i] - pos[i - 1]) / dt for i in range(1, n + 1)]
        acc = [0.0] + [(vel[i] - vel[i - 1]) / dt for i in range(1, n + 1)]
        w = [m.gear * v for v in vel]
        a = [m.gear * v for v in acc]
        u = []
        for i in range(n + 1):
            sgn = 0.0 if w[i] == 0 else math.copysign(1.0, w[i])
            u1 = (m.J * m.R / m.Kt) * a[i] + m.Kb * w[i]
            u2 = (m.Fv * m.R / m.Kt) * w[i]
            u3 = sgn * m.Fc * m.R / m.Kt
            u4 = (m.Fs - m.Fc) * (m.R / m.Kt) * sgn if i < 4 else 0.0
            u.append(u1 + u2 + u3 + u4)
        out["vel" + name] = w
        out["a" + name] = a
        out["u" + name] = u
    return out
