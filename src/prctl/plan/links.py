"""The PR linkage's loads at its joints (seed A.32, ungeared; docs/design.md §5).

Written with numpy so it serves whole tables (the coupled feedforward); the plant's
per-step hot loop keeps its own float copy of these two lines for speed.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from prctl.config import Geometry

FloatArray = NDArray[np.float64]


def link_loads(
    g: Geometry,
    theta: FloatArray,
    theta_v: FloatArray,
    theta_a: FloatArray,
    xoa_a: FloatArray,
) -> tuple[FloatArray, FloatArray]:
    """Torque on the rotation joint (N*m) and force on the carriage (N)."""
    coupling = g.m2 * g.l2 + g.m3 * g.l1
    inertia = g.m2 * g.l2**2 + g.m3 * g.l1**2 + g.izz2
    mass = g.m1 + g.m2 + g.m3
    s = np.sin(theta)
    tau = inertia * theta_a - coupling * s * xoa_a
    force = mass * xoa_a - coupling * (s * theta_a + np.cos(theta) * theta_v**2)
    return tau, force
