"""The twelve files TRQJOHN.C wrote, in its units and `%f` format (docs/design.md §8).

One value a line, so the thesis's MATLAB scripts `load` them unchanged. Positions of the
translation are in inches; rates are at the motor shaft (rad/s, rad/s^2), as in the C.
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from prctl.atomic import write_text_atomic
from prctl.plan.inverse_model import CommandTable

METRE_PER_INCH = 0.0254

TABLE_FILES = (
    "uth.txt",
    "ux.txt",
    "posth.txt",
    "posx.txt",
    "velth.txt",
    "velx.txt",
    "ath.txt",
    "ax.txt",
)
AD_FILES = ("ch0.txt", "ch1.txt", "ch2.txt", "ch3.txt")


def write_column(path: Path, values: Iterable[float]) -> None:
    write_text_atomic(path, "".join(f"{v:f}\n" for v in values))


def write_legacy_table(directory: Path, table: CommandTable) -> None:
    """uth ux (motor volts), posth (rad), posx (in), vel* (rad/s), a* (rad/s^2)."""
    directory.mkdir(parents=True, exist_ok=True)
    tr = table.trajectory
    columns: dict[str, NDArray[np.float64]] = {
        "uth.txt": table.theta.u,
        "ux.txt": table.xoa.u,
        "posth.txt": tr.theta,
        "posx.txt": tr.xoa / METRE_PER_INCH,
        "velth.txt": table.theta.w,
        "velx.txt": table.xoa.w,
        "ath.txt": table.theta.alpha,
        "ax.txt": table.xoa.alpha,
    }
    for name in TABLE_FILES:
        write_column(directory / name, columns[name])


def write_legacy_inputs(directory: Path, ai_volts: NDArray[np.float64]) -> None:
    """ch0..ch3: the A/D volts recorded each tick (an (n, 4) array)."""
    directory.mkdir(parents=True, exist_ok=True)
    for channel, name in enumerate(AD_FILES):
        write_column(directory / name, ai_volts[:, channel])
