"""`prctl identify`: run the identification experiment (or read records), fit, write the rig."""

from __future__ import annotations

from datetime import datetime
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from prctl.cli import moving, options

if TYPE_CHECKING:
    from prctl.boards.base import Board
    from prctl.config import RigConfig
    from prctl.identify.excitation import Axis
    from prctl.identify.fit import AxisFit
    from prctl.records.reader import RunRecord
    from prctl.runner import AbortRequest, MoveOptions, PlannedMove, RunResult
    from prctl.runner.progress import ProgressCallback

AXIS_CHOICES: dict[str, tuple[Axis, ...]] = {
    "theta": ("theta",),
    "xoa": ("xoa",),
    "both": ("theta", "xoa"),
}


def identify(
    rig: Annotated[str, typer.Option("--rig", help=options.RIG_HELP)],
    write: Annotated[
        str,
        typer.Option(
            "--write", help="the rig TOML to write with the identified values", metavar="PATH"
        ),
    ],
    board: moving.BoardOption = None,
    axis: Annotated[str, typer.Option("--axis", help="theta, xoa or both")] = "both",
    yes: moving.YesOption = False,
    virtual_time: moving.VirtualTimeOption = False,
    runs_dir: moving.RunsDirOption = "runs",
    rt_priority: moving.RtPriorityOption = None,
    no_rt: moving.NoRtOption = False,
    from_runs: Annotated[
        list[Path] | None,
        typer.Option(
            "--from",
            help="fit these run directories instead of running the experiment "
            "(repeat the option; from ordinary moves only Tc)",
        ),
    ] = None,
) -> None:
    """Measure the motors' J, Tc, Ts and D: exit 0 written, 1 stopped, 2 bad input, 130 SIGINT."""
    from prctl.errors import ConfigError
    from prctl.identify.inputs import check_record
    from prctl.identify.usable import NotIdentifiedError, UnusableExperimentError
    from prctl.records.reader import load_run

    config = options.rig(rig)
    if axis not in AXIS_CHOICES:
        raise ConfigError(f"unknown axis {axis!r}; choose theta, xoa or both", key="--axis")
    axes = AXIS_CHOICES[axis]
    target = options.output_file(write, "--write", ".toml")
    if from_runs:
        records = [load_run(path) for path in from_runs]
        for record in records:
            check_record(config, record)
        _fit_and_write(config, records, axes, target)
        return
    setup = moving.check(
        config, "the experiment", board, runs_dir, yes, virtual_time, rt_priority, no_rt
    )
    records = [_experiment(setup, axes)]
    try:
        _fit_and_write(config, records, axes, target)
    except NotIdentifiedError as exc:
        raise UnusableExperimentError(str(exc)) from None


def _experiment(setup: moving.RunSetup, axes: tuple[Axis, ...]) -> RunRecord:
    """Run the experiment as `prctl run` runs a move; exits unless it completed."""
    from prctl.identify.experiment import run_experiment
    from prctl.records.reader import load_run

    def play(
        device: Board, settings: MoveOptions, abort: AbortRequest, view: ProgressCallback
    ) -> RunResult:
        return run_experiment(
            setup.config, device, setup.clock, axes, settings, abort=abort, progress=view
        )

    result = moving.move_rig(
        setup,
        play,
        describe=lambda planned: [_plan_text(planned, axes)],
        question="start the experiment?",
    )
    typer.echo(str(result.run_dir))
    if result.exit_code != 0:
        typer.echo("the experiment did not complete: nothing fitted, no rig file written", err=True)
        raise typer.Exit(result.exit_code)
    return load_run(result.run_dir)


def _plan_text(planned: PlannedMove, axes: tuple[str, ...]) -> str:
    from prctl.identify.excitation import TRAVEL_SHARE

    tr = planned.table.trajectory
    longest = tr.ticks * float(tr.t[1] - tr.t[0])
    return (
        f"identification of {' then '.join(axes)}: at most {longest:.0f} s, decided on the "
        f"readings as it goes; each joint kept within {TRAVEL_SHARE:.0%} of its room to the "
        "travel limit it moves toward"
    )


#: the written file's word on the values it carries that are effective, not physical
EFFECTIVE_HEADER = (
    "Effective values, not physical: voltage and position see a motor only through its",
    "torque per volt N*Kt/R, its damping N*(Kb + D*R/Kt) and its friction in volts Tc*R/Kt,",
    "Ts*R/Kt. So R, Kt, Kb, D and L are held as they were, and J, Tc, Ts, gear_ratio and",
    "stribeck_velocity are the values that make this file's model (its tables and the PID",
    "gains from it) move as the rig moved; where the motor's R or Kt differ from those",
    "held, they differ from its nameplate and gearbox too.",
)


def _fit_and_write(
    config: RigConfig, records: list[RunRecord], axes: tuple[Axis, ...], write: Path
) -> None:
    import json

    from rich.console import Console

    from prctl.atomic import write_text_atomic
    from prctl.identify.figures import fit_figure
    from prctl.identify.fit import EFFECTIVE_KEYS, fit_axes, with_motor
    from prctl.identify.fit_inputs import fit_inputs
    from prctl.identify.report import fits_json, replacements, show_fits
    from prctl.identify.rigfile import RigValuesError, rig_file_text
    from prctl.identify.usable import NotIdentifiedError, check_fits
    from prctl.tune.gains import gain_replacements, model_gains

    inputs = fit_inputs(config, records, axes)
    keys = inputs.keys
    typer.echo(f"fitting {', '.join(keys)} of {', '.join(axes)} ...")
    fits: list[AxisFit] = fit_axes(config, inputs.plan, keys, inputs.starts, inputs.ramps)
    show_fits(fits, config, Console(width=120))
    check_fits(fits)
    header = [
        f"{write.name}: {config.name} with motor values identified by `prctl identify`",
        f"on {datetime.now().astimezone().isoformat(timespec='seconds')} from:",
        *(f"  {record.path}" for record in records),
        f"Everything else is {config.source} as it was; identify.json in each record holds",
        "the fit (standard errors, residuals, what was held and why).",
        *(EFFECTIVE_HEADER if set(EFFECTIVE_KEYS) <= set(keys) else ()),
        "",
    ]
    identified = config
    for fit in fits:
        identified = with_motor(identified, fit.axis, dict(fit.values))
    # The feedback is tuned for the motors just measured (docs/design.md §4), in the same file.
    written = replacements(fits) | gain_replacements(
        model_gains(identified), "from the identified model (prctl tune)"
    )
    try:
        text, _ = rig_file_text(config, written, header, write)
    except RigValuesError as exc:
        # the file was never the problem: the values fitted make a rig the config refuses
        raise NotIdentifiedError(
            f"the rig identified and tuned from this fit is out of the config's bounds "
            f"({str(exc).removeprefix(f'{write}: ')}); nothing written",
            source=", ".join(str(record.path) for record in records),
        ) from None
    for record in records:
        for fit in fits:
            png = record.path / "figures" / f"identify-{fit.axis}.png"
            try:
                fit_figure(config, fit, png)
            except OSError as exc:
                raise options.write_error(exc, png, "--from") from None
            typer.echo(f"figure: {png}")
        report = record.path / "identify.json"
        try:
            write_text_atomic(report, json.dumps(fits_json(fits), indent=2) + "\n")
        except OSError as exc:
            raise options.write_error(exc, report, "--from") from None
    try:
        write_text_atomic(write, text)
    except OSError as exc:
        raise options.write_error(exc, write, "--write") from None
    typer.echo(f"rig written: {write}")
