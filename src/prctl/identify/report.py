"""The fit's results as the operator reads them, and as the record and rig file keep them."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from rich.console import Console
from rich.table import Table

from prctl.config import RigConfig
from prctl.identify.estimate import model_observed
from prctl.identify.excitation import Axis
from prctl.identify.fit import EFFECTIVE_KEYS, UNITS, AxisFit, with_motor
from prctl.identify.rigfile import Replacement
from prctl.plant.dynamics import Drives


def change_percent(config: float, value: float) -> str:
    return "–" if config == 0.0 else f"{(value / config - 1.0) * 100.0:+.1f} %"


#: what the rig's motor values combine into, as voltage and position show them (one row
#: each): the label, the `Observed` field (None: the torque per volt) and the unit per axis
COMBINED = (
    ("torque per volt N*Kt/R", None, ("N*m/V", "N/V")),
    ("damping in volts N*(Kb + D*R/Kt)", "k_v", ("V*s/rad", "V*s/m")),
    ("inertia in volts (J*N^2 + I)*R/(N*Kt)", "k_a", ("V*s^2/rad", "V*s^2/m")),
    ("Coulomb friction in volts Tc*R/Kt", "u_c", ("V", "V")),
    ("break-away in volts Ts*R/Kt", "u_s", ("V", "V")),
)
#: the motor keys the table lists as held where the fit did not free them
HELD_KEYS = ("R", "Kt", "Kb", "D", "L", "stribeck_velocity")
HELD_UNITS = {
    "R": "ohm",
    "Kt": "N*m/A",
    "Kb": "V*s/rad",
    "D": "N*m*s/rad",
    "L": "H",
    "stribeck_velocity": "rad/s",
}


def _combined(rig: RigConfig, axis: Axis, field: str | None) -> float:
    if field is not None:
        return float(getattr(model_observed(rig, axis), field))
    drives = Drives.of(rig)
    drive = drives.theta if axis == "theta" else drives.xoa
    return drive.gearing * drive.motor.Kt / drive.motor.R


def show_fits(fits: Sequence[AxisFit], rig: RigConfig, console: Console) -> None:
    """Per motor key: config value, identified ± standard error, change, and whether it
    was fitted or held; then what they combine into (config and identified), the
    residuals and why the held ones were held."""
    table = Table(title="identified motor values (SI)")
    for column in ("key", "config", "identified ± error", "change", "unit", "how"):
        table.add_column(column, justify="left" if column in ("key", "unit", "how") else "right")
    identified = rig
    for fit in fits:
        identified = with_motor(identified, fit.axis, dict(fit.values))
    for fit in fits:
        motor = getattr(rig, fit.axis).motor
        for key, value in fit.values.items():
            config = fit.config[key]
            how = "fitted, effective" if key in EFFECTIVE_KEYS else "fitted"
            table.add_row(
                f"{fit.axis}.motor.{key}",
                f"{config:.5g}",
                f"{value:.5g} ± {fit.errors[key]:.2g}",
                change_percent(config, value),
                UNITS[key],
                how,
            )
        for key in dict.fromkeys((*HELD_KEYS, *UNITS)):
            if key in fit.values:
                continue
            value = getattr(motor, key)
            if value is None:
                continue
            unit = HELD_UNITS.get(key) or UNITS[key]
            table.add_row(
                f"{fit.axis}.motor.{key}", f"{value:.5g}", f"{value:.5g}", "", unit, "held"
            )
    console.print(table)
    seen = Table(title="what voltage and position show of each joint")
    for column in ("axis", "combination", "config", "identified", "change", "unit", "how"):
        seen.add_column(
            column, justify="right" if column in ("config", "identified", "change") else "left"
        )
    for fit in fits:
        index = 0 if fit.axis == "theta" else 1
        for label, field, units in COMBINED:
            before = _combined(rig, fit.axis, field)
            after = _combined(identified, fit.axis, field)
            seen.add_row(
                fit.axis,
                label,
                f"{before:.5g}",
                f"{after:.5g}",
                change_percent(before, after),
                units[index],
                "combined",
            )
    console.print(seen)
    for fit in fits:
        console.print(
            f"{fit.axis}: residual {fit.rms_counts_config:.2f} counts RMS with the config's "
            f"values, {fit.rms_counts:.2f} with the identified ({fit.simulations} simulations)"
        )
        for key, why in fit.held.items():
            console.print(f"  {key} {why}")


def replacements(fits: Sequence[AxisFit]) -> dict[str, Replacement]:
    """The rig-file keys the fits identified, each with its error as the line's comment."""
    out: dict[str, Replacement] = {}
    for fit in fits:
        values = dict(fit.values)
        # the config refuses Ts < Tc; a fit can land there when the two are close
        ts = max(values.get("Ts", fit.config["Ts"]), values.get("Tc", fit.config["Tc"]))
        if ts != fit.config["Ts"]:
            values["Ts"] = ts
        for key, value in values.items():
            out[f"{fit.axis}.motor.{key}"] = Replacement(
                value, UNITS[key], "identified", fit.errors.get(key)
            )
    return out


def fits_json(fits: Sequence[AxisFit]) -> dict[str, Any]:
    """The results for identify.json (SI, unit-suffixed names as meta.json)."""
    return {
        fit.axis: {
            "values": fit.values,
            "errors": fit.errors,
            "config": {key: fit.config[key] for key in fit.values},
            "units": {key: UNITS[key] for key in fit.values},
            "held": fit.held,
            "rms_counts_config": fit.rms_counts_config,
            "rms_counts": fit.rms_counts,
            "simulations": fit.simulations,
            "windows": [w.source for w in fit.windows],
        }
        for fit in fits
    }
