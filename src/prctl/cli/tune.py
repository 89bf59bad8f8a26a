"""`prctl tune`: PID gains from the rig's motor model, printed and optionally written.

A lab that changes a motor, or whose rig differs from the thesis's, gets feedback
tuned for the rig it has (`prctl.tune.gains`): the command prints each gain's current
and proposed value and, with `--write`, writes the rig's own file with them (comments
and units kept, validated before it is written). `--plant` takes the motor values from
a plant overlay first, and the written file then carries those too: a complete rig
for that plant.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Annotated

import typer

from prctl.cli import options

if TYPE_CHECKING:
    from prctl.config import RigConfig
    from prctl.identify.rigfile import Replacement

#: each motor key's SI unit ("" for a plain number), for writing an overlay's values
MOTOR_UNITS = {
    "J": "kg*m**2",
    "R": "ohm",
    "L": "H",
    "Kt": "N*m/A",
    "Kb": "V*s/rad",
    "D": "N*m*s/rad",
    "Tc": "N*m",
    "Ts": "N*m",
    "gear_ratio": "",
    "radius": "m",
    "stribeck_velocity": "rad/s",
    "supply": "V",
    "peak_current": "A",
}


def _motor_replacements(base: RigConfig, model: RigConfig, overlay: str) -> dict[str, Replacement]:
    """The motor values the overlay changed, to write beside the gains."""
    from prctl.identify.rigfile import Replacement

    out: dict[str, Replacement] = {}
    for axis in ("theta", "xoa"):
        was, now = getattr(base, axis).motor, getattr(model, axis).motor
        for key, unit in MOTOR_UNITS.items():
            value = getattr(now, key)
            if value is not None and value != getattr(was, key):
                out[f"{axis}.motor.{key}"] = Replacement(value, unit, f"from {overlay}")
    return out


def tune(
    rig: Annotated[str, typer.Option("--rig", help=options.RIG_HELP)],
    plant: Annotated[
        str | None,
        typer.Option(
            "--plant", help="take the motor values from a plant overlay (name or path) first"
        ),
    ] = None,
    write: Annotated[
        str | None,
        typer.Option(
            "--write",
            help="write the rig file with the proposed gains to FILE.toml",
            metavar="PATH",
        ),
    ] = None,
) -> None:
    """Print PID gains derived from the rig's motor model; --write writes them."""
    from prctl.config import with_plant
    from prctl.identify.rigfile import write_rig
    from prctl.tune.gains import GAIN_UNITS, OMEGA_T, gain_replacements, gain_values, model_gains

    target = None if write is None else options.output_file(write, "--write", ".toml")
    base = options.rig(rig)
    model = base if plant is None else with_plant(base, plant)
    gains = model_gains(model)
    typer.echo(
        f"gains from the motor model of {model.source}: the three closed-loop poles at "
        f"-{gains.theta.omega:.3g} rad/s (omega * period = {OMEGA_T})"
    )
    proposed = gain_values(gains)
    typer.echo(f"{'key':<14} {'current':>22} {'proposed':>22}")
    for dotted, value in proposed.items():
        axis, _, key = dotted.split(".")
        unit = GAIN_UNITS[axis][key]
        current = getattr(getattr(base, axis).pid, key)
        typer.echo(f"{dotted:<14} {f'{current:.6g} {unit}':>22} {f'{value:.6g} {unit}':>22}")
    if target is None:
        return
    replacements = gain_replacements(gains, "from the motor model (prctl tune)")
    header = [f"Written by prctl tune from {model.source}: PID gains from the motor model."]
    if plant is not None:
        replacements |= _motor_replacements(base, model, plant)
        header.append(f"Motor values from the plant overlay {plant}.")
    try:
        write_rig(base, replacements, header, target)
    except OSError as exc:
        raise options.write_error(exc, target, "--write") from None
    typer.echo(f"wrote {target}")
