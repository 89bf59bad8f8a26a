"""The fit's results as the operator reads them, and as the record and rig file keep them."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from rich.console import Console
from rich.table import Table

from prctl.identify.fit import UNITS, AxisFit
from prctl.identify.rigfile import Replacement


def change_percent(config: float, value: float) -> str:
    return "–" if config == 0.0 else f"{(value / config - 1.0) * 100.0:+.1f} %"


def show_fits(fits: Sequence[AxisFit], console: Console) -> None:
    """Key, config value, identified ± standard error, change; then residuals and what was held."""
    table = Table(title="identified motor values (SI)")
    for column in ("key", "config", "identified ± error", "change", "unit"):
        table.add_column(column, justify="left" if column in ("key", "unit") else "right")
    for fit in fits:
        for key, value in fit.values.items():
            config = fit.config[key]
            table.add_row(
                f"{fit.axis}.motor.{key}",
                f"{config:.5g}",
                f"{value:.5g} ± {fit.errors[key]:.2g}",
                change_percent(config, value),
                UNITS[key],
            )
    console.print(table)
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
