"""The readable form of `prctl compare`: measured against simulated, joint by joint."""

from __future__ import annotations

from rich.console import Console
from rich.table import Table

from prctl.comparison import Comparison, JointComparison
from prctl.figures.summary import format_value

JOINT_ROWS = (
    "RMS difference, measured − simulated",
    "max |difference|",
    "planned final",
    "measured final",
    "simulated final",
    "measured final error (+ past, − short)",
    "simulated final error (+ past, − short)",
    "measured overshoot (past goal and back)",
    "simulated overshoot (past goal and back)",
)


def _percent(value: float | None) -> str:
    return "–" if value is None else f"{value:+.2%}"


def overshoot_text(value: float | None) -> str:
    """An overshoot for people: "none" where the path never came back from past the goal."""
    if value is None:
        return "–"
    return "none" if value == 0.0 else f"{value:.2%}"


def joint_note(joint: JointComparison) -> str:
    """One joint's final errors and overshoots, for the compare figure."""
    return (
        f"final error: measured {_percent(joint.measured_final_error_pu)}, "
        f"simulated {_percent(joint.simulated_final_error_pu)}\n"
        f"overshoot: measured {overshoot_text(joint.measured_overshoot_pu)}, "
        f"simulated {overshoot_text(joint.simulated_overshoot_pu)}"
    )


def _joint_cells(joint: JointComparison, unit: str) -> list[str]:
    """One joint's column, in the order of JOINT_ROWS."""
    return [
        format_value(joint.rms_difference, unit),
        format_value(joint.max_abs_difference, unit),
        format_value(joint.planned_final, unit),
        format_value(joint.measured_final, unit),
        format_value(joint.simulated_final, unit),
        _percent(joint.measured_final_error_pu),
        _percent(joint.simulated_final_error_pu),
        overshoot_text(joint.measured_overshoot_pu),
        overshoot_text(joint.simulated_overshoot_pu),
    ]


def show_comparison(comparison: Comparison, plant_label: str, console: Console) -> None:
    joints = Table(
        title=f"measured vs simulated ({plant_label})",
        caption="final errors and overshoots are per unit of the planned stroke",
    )
    for column in ("", "θ", "xoa"):
        joints.add_column(column)
    theta, xoa = _joint_cells(comparison.theta, "rad"), _joint_cells(comparison.xoa, "m")
    for row in zip(JOINT_ROWS, theta, xoa, strict=True):
        joints.add_row(*row)
    picture = Table(title="picture point error, of target x, y")
    for column in ("", "x", "y"):
        picture.add_column(column)
    for label, errors in (
        ("measured", comparison.measured_error_pu),
        ("simulated", comparison.simulated_error_pu),
    ):
        picture.add_row(label, _percent(errors["x"]), _percent(errors["y"]))
    console.print(joints)
    console.print(picture)
