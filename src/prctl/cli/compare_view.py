"""The readable form of `prctl compare`: measured against simulated, joint by joint."""

from __future__ import annotations

from rich.console import Console
from rich.table import Table

from prctl.comparison import Comparison, JointComparison
from prctl.figures.summary import format_value


def _percent(value: float | None) -> str:
    return "–" if value is None else f"{value:+.2%}"


def _joint_rows(table: Table, name: str, unit: str, joint: JointComparison) -> None:
    table.add_row(name, "RMS difference", format_value(joint.rms_difference, unit), "")
    table.add_row("", "max |difference|", format_value(joint.max_abs_difference, unit), "")
    table.add_row(
        "",
        "final (planned " + format_value(joint.planned_final, unit) + ")",
        format_value(joint.measured_final, unit),
        format_value(joint.simulated_final, unit),
    )
    table.add_row(
        "",
        "overshoot (per unit of stroke)",
        _percent(joint.measured_overshoot_pu),
        _percent(joint.simulated_overshoot_pu),
    )


def show_comparison(comparison: Comparison, plant_label: str, console: Console) -> None:
    table = Table(title=f"measured vs simulated ({plant_label})")
    for column in ("joint", "", "measured", "simulated"):
        table.add_column(column)
    _joint_rows(table, "θ", "rad", comparison.theta)
    _joint_rows(table, "xoa", "m", comparison.xoa)
    for axis in ("x", "y"):
        table.add_row(
            "picture",
            f"error {axis} (per unit)",
            _percent(comparison.measured_error_pu[axis]),
            _percent(comparison.simulated_error_pu[axis]),
        )
    console.print(table)
