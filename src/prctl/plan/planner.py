"""The setpoint programmer (docs/design.md §3): a cubic path of the picture point to the camera.

Pure and vectorised: the whole move is planned before anything moves, so an unreachable
target is refused up front.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from prctl.config import Geometry
from prctl.errors import UnreachableError

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Pose:
    """Joint coordinates: theta (rad) and xoa (m)."""

    theta: float
    xoa: float


@dataclass(frozen=True)
class Trajectory:
    """Joint set points and their derivatives at k = 0..N (N + 1 samples, SI)."""

    t: FloatArray
    theta: FloatArray
    xoa: FloatArray
    theta_v: FloatArray
    theta_a: FloatArray
    xoa_v: FloatArray
    xoa_a: FloatArray
    #: the picture point's path in the base frame
    x_sp: FloatArray
    y_sp: FloatArray

    @property
    def ticks(self) -> int:
        return len(self.t)

    @classmethod
    def differenced(
        cls,
        t: FloatArray,
        theta: FloatArray,
        xoa: FloatArray,
        picture: tuple[FloatArray, FloatArray],
        period: float,
    ) -> Trajectory:
        """Joint set points with the thesis's backward-difference derivatives (what
        TRQJOHN.C played), and the picture point's path (`x_sp`, `y_sp`)."""
        theta_v, theta_a = backward_differences(theta, period)
        xoa_v, xoa_a = backward_differences(xoa, period)
        x_sp, y_sp = picture
        return cls(t, theta, xoa, theta_v, theta_a, xoa_v, xoa_a, x_sp, y_sp)


def tip(
    geometry: Geometry, theta: FloatArray | float, xoa: FloatArray | float
) -> tuple[FloatArray, FloatArray]:
    """The rotating link's tip (X, Y) for joint coordinates (docs/design.md §2)."""
    return (
        np.asarray(xoa + geometry.l1 * np.cos(theta), dtype=np.float64),
        np.asarray(geometry.l1 * np.sin(theta), dtype=np.float64),
    )


def backward_differences(p: FloatArray, dt: float) -> tuple[FloatArray, FloatArray]:
    """The thesis's derivatives: v_0 = 0, v_k = (p_k - p_{k-1})/dt; a likewise from v."""
    v = np.zeros_like(p)
    v[1:] = np.diff(p) / dt
    a = np.zeros_like(p)
    a[1:] = np.diff(v) / dt
    return v, a


def plan_move(
    geometry: Geometry,
    start: Pose,
    x: float,
    y: float,
    *,
    move_time: float,
    period: float,
    theta_travel: tuple[float, float],
    xoa_travel: tuple[float, float],
    derivatives: Literal["backward", "analytic"] = "backward",
) -> Trajectory:
    """Plan the move that brings picture point (x, y) (local frame, m) under the camera.

    Raises `UnreachableError` when the path leaves the link's reach or the travel limits.
    """
    problem = travel_problem(start, theta_travel, xoa_travel)
    if problem is not None:
        raise UnreachableError(f"{problem}; move the rig inside them first", sample=0)
    l1 = geometry.l1
    n = round(move_time / period)
    k = np.arange(n + 1, dtype=np.float64)
    t = k * period
    tau = t / move_time
    s = 3.0 * tau**2 - 2.0 * tau**3
    xp0 = start.xoa + l1 * np.cos(start.theta) + x
    yp0 = l1 * np.sin(start.theta) + y
    dx = geometry.x_camera - xp0
    dy = 0.0 - yp0
    x_sp = xp0 + s * dx
    y_sp = yp0 + s * dy
    u = (y_sp - y) / l1
    beyond = np.flatnonzero(np.abs(u) > 1.0)
    if beyond.size:
        first = int(beyond[0])
        raise UnreachableError(
            f"target x={x:.6g} m, y={y:.6g} m is out of reach: at t={t[first]:.2f} s the "
            f"picture point is {abs(y_sp[first] - y):.4g} m from the axis, more than the "
            f"link's {l1:.4g} m; choose a smaller |y|",
            sample=first,
        )
    theta = np.arcsin(u)
    xoa = x_sp - l1 * np.cos(theta) - x
    _check_travel("theta", theta, t, theta_travel, "rad")
    _check_travel("xoa", xoa, t, xoa_travel, "m")
    if derivatives == "backward":
        return Trajectory.differenced(t, theta, xoa, (x_sp, y_sp), period)
    s_d = (6.0 * tau - 6.0 * tau**2) / move_time
    s_dd = (6.0 - 12.0 * tau) / move_time**2
    u_d = s_d * dy / l1
    u_dd = s_dd * dy / l1
    c = np.cos(theta)
    theta_v = u_d / c
    theta_a = u_dd / c + u * u_d**2 / c**3
    xoa_v = s_d * dx + l1 * np.sin(theta) * theta_v
    xoa_a = s_dd * dx + l1 * (np.cos(theta) * theta_v**2 + np.sin(theta) * theta_a)
    return Trajectory(
        t=t,
        theta=theta,
        xoa=xoa,
        theta_v=theta_v,
        theta_a=theta_a,
        xoa_v=xoa_v,
        xoa_a=xoa_a,
        x_sp=x_sp,
        y_sp=y_sp,
    )


def travel_problem(
    start: Pose, theta_travel: tuple[float, float], xoa_travel: tuple[float, float]
) -> str | None:
    """Which joint of a start pose is outside its travel limits, in words; None if neither.

    The planner refuses such a start, and the simulator a start pose given in its URL.
    """
    for name, value, (low, high), unit in (
        ("theta", start.theta, theta_travel, "rad"),
        ("xoa", start.xoa, xoa_travel, "m"),
    ):
        if not low <= value <= high:
            return (
                f"start {name} = {value:.6g} {unit} is outside the travel limits "
                f"[{low:.6g}, {high:.6g}] {unit}"
            )
    return None


def _check_travel(
    name: str, p: FloatArray, t: FloatArray, travel: tuple[float, float], unit: str
) -> None:
    low, high = travel
    outside = np.flatnonzero((p < low) | (p > high))
    if outside.size:
        k = int(outside[0])
        raise UnreachableError(
            f"the move takes {name} to {p[k]:.6g} {unit} at t={t[k]:.2f} s, outside the "
            f"travel limits [{low:.6g}, {high:.6g}] {unit}; choose a closer target",
            sample=k,
        )
