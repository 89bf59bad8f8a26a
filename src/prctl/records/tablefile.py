"""`table.csv`: the planned move and its commands, in SI, one row per sample."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from prctl.atomic import write_atomic
from prctl.plan.inverse_model import CommandTable
from prctl.records.legacy import write_legacy_table

COLUMNS = (
    "k",
    "t_s",
    "theta_rad",
    "xoa_m",
    "theta_v_rad_per_s",
    "xoa_v_m_per_s",
    "theta_a_rad_per_s2",
    "xoa_a_m_per_s2",
    "w_theta_rad_per_s",
    "w_xoa_rad_per_s",
    "alpha_theta_rad_per_s2",
    "alpha_xoa_rad_per_s2",
    "u_theta_v",
    "u_xoa_v",
    "ao0_v",
    "ao1_v",
)


def table_columns(table: CommandTable) -> NDArray[np.float64]:
    tr = table.trajectory
    return np.column_stack(
        [
            np.arange(tr.ticks, dtype=np.float64),
            tr.t,
            tr.theta,
            tr.xoa,
            tr.theta_v,
            tr.xoa_v,
            tr.theta_a,
            tr.xoa_a,
            table.theta.w,
            table.xoa.w,
            table.theta.alpha,
            table.xoa.alpha,
            table.theta.u,
            table.xoa.u,
            table.theta.dac,
            table.xoa.dac,
        ]
    )


def write_table_csv(path: Path, table: CommandTable) -> None:
    columns = table_columns(table)
    fmt = ["%d"] + ["%.10g"] * (len(COLUMNS) - 1)
    write_atomic(
        path,
        lambda partial: np.savetxt(
            partial, columns, delimiter=",", header=",".join(COLUMNS), comments="", fmt=fmt
        ),
    )


def read_table_csv(path: Path) -> dict[str, NDArray[np.float64]]:
    """The columns of a `table.csv` by name."""
    return parse_table_csv(path.read_text())


def parse_table_csv(text: str) -> dict[str, NDArray[np.float64]]:
    """The columns of a `table.csv`'s text by name."""
    data = np.loadtxt(io.StringIO(text), delimiter=",", skiprows=1, ndmin=2)
    header = text.split("\n", 1)[0].split(",")
    return {name: data[:, i] for i, name in enumerate(header)}


def save_table(directory: Path, table: CommandTable) -> None:
    """`table.csv` and the eight legacy table files under `legacy/`."""
    directory.mkdir(parents=True, exist_ok=True)
    write_table_csv(directory / "table.csv", table)
    write_legacy_table(directory / "legacy", table)
