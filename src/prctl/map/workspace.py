"""Where the picture point can be sent: the reach region, its grid, a file of set points.

A move ends with the picture point under the camera, so its final joints depend on the
set point alone (docs/design.md §2): theta = −asin(y/l1), xoa = x_c − x − l1·cos(theta).
The set points whose final joints lie inside both travels form the reach region; its
boundary is that rectangle of joints mapped into the picture point's plane. The planner
may still refuse a point inside it (its path leaves a travel on the way): such points
are marked unreachable with the planner's reason.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from prctl.config import RigConfig
from prctl.errors import ConfigError
from prctl.units import cli_quantity

FloatArray = NDArray[np.float64]
#: points drawn along each edge of the reach boundary
EDGE_POINTS = 64
#: most set points a map takes (a grid of 300 × 300)
MAX_POINTS = 90_000


@dataclass(frozen=True)
class SetPoint:
    x_m: float
    y_m: float


def reach_boundary(rig: RigConfig) -> tuple[FloatArray, FloatArray]:
    """The reach region's boundary (x, y) in m, a closed curve."""
    g = rig.geometry
    (t_lo, t_hi), (x_lo, x_hi) = rig.theta.travel, rig.xoa.travel
    theta = np.linspace(t_lo, t_hi, EDGE_POINTS)
    xoa = np.linspace(x_lo, x_hi, EDGE_POINTS)
    edges_theta = np.concatenate(
        [theta, np.full(EDGE_POINTS, t_hi), theta[::-1], [t_lo] * EDGE_POINTS]
    )
    edges_xoa = np.concatenate(
        [np.full(EDGE_POINTS, x_lo), xoa, np.full(EDGE_POINTS, x_hi), xoa[::-1]]
    )
    x = g.x_camera - edges_xoa - g.l1 * np.cos(edges_theta)
    y = -g.l1 * np.sin(edges_theta)
    return x, y


def grid(rig: RigConfig, side: int) -> list[SetPoint]:
    """`side` × `side` set points over the reach region's bounding box, row by row."""
    if not 2 <= side or side * side > MAX_POINTS:
        raise ConfigError(
            f"--grid must be from 2 to {int(MAX_POINTS**0.5)} points a side, got {side}",
            key="--grid",
        )
    bx, by = reach_boundary(rig)
    xs = np.linspace(bx.min(), bx.max(), side)
    ys = np.linspace(by.min(), by.max(), side)
    return [SetPoint(float(x), float(y)) for y in ys for x in xs]


def read_points(path: Path) -> list[SetPoint]:
    """A CSV file with columns `x` and `y` (a header line naming them), one set point a
    row; values as on the command line (`3.5 mm`; a bare number is in inches)."""
    where = str(path)
    try:
        with path.open(newline="", encoding="utf-8") as f:
            rows = list(csv.DictReader(f))
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise ConfigError(f"cannot read the points file {where}: {exc}", key="--points") from None
    if not rows or not {"x", "y"} <= set(rows[0]):
        raise ConfigError(
            f"the points file {where} needs a header line with columns x and y and at least "
            "one row (x,y then e.g. 3.5 mm,3.5 mm)",
            key="--points",
        )
    if len(rows) > MAX_POINTS:
        raise ConfigError(
            f"the points file {where} has more than {MAX_POINTS} rows", key="--points"
        )
    points = []
    for line, row in enumerate(rows, start=2):
        values = []
        for column in ("x", "y"):
            text = row[column]
            if text is None:
                raise ConfigError(f"{where} line {line}: no {column} value", key="--points")
            values.append(
                cli_quantity(
                    text.strip(),
                    bare_unit="in",
                    si_unit="m",
                    option=f"{where} line {line} {column}",
                )
            )
        points.append(SetPoint(values[0], values[1]))
    return points
