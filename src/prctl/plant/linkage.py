"""The PR linkage's constants for the plant, with the equations they enter.

Seed A.32 (`prctl.plan.links.link_loads`, numpy), rearranged for the hot loop. In joint
coordinates, with `m` the motor inertia reflected to the joint (J * gearing**2) and
`f` the motor's generalised force at the joint (gearing * motor torque - external load):

    (m_theta + I) * theta'' - C sin(theta) * xoa''                 = f_theta
    -C sin(theta) * theta'' + (m_xoa + M) * xoa''  = f_xoa + C cos(theta) * theta'**2

with I = m2 l2² + m3 l1² + Izz2, C = m2 l2 + m3 l1, M = m1 + m2 + m3. A stuck axis is
held at zero acceleration and drops its row; its row's residual is what the stiction
has to hold.
"""

from __future__ import annotations

from dataclasses import dataclass

from prctl.config import Geometry


@dataclass(frozen=True, slots=True)
class Linkage:
    inertia: float  # I, kg m² about the rotation joint
    coupling: float  # C, kg m
    mass: float  # M, kg on the carriage

    @classmethod
    def of(cls, g: Geometry) -> Linkage:
        return cls(
            inertia=g.m2 * g.l2**2 + g.m3 * g.l1**2 + g.izz2,
            coupling=g.m2 * g.l2 + g.m3 * g.l1,
            mass=g.m1 + g.m2 + g.m3,
        )
