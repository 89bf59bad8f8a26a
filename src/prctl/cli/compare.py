"""`prctl compare`: replay a recorded run's D/A volts into the plant model, side by side."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from prctl.cli.plot import RUN_DIR_HELP


def compare(
    run_dir: Annotated[Path, typer.Argument(help=RUN_DIR_HELP)],
    plant: Annotated[
        str | None,
        typer.Option(
            "--plant", help="overlay a plant file (configs/plants/ name or path) on the run's rig"
        ),
    ] = None,
    rig: Annotated[
        str | None,
        typer.Option(
            "--rig",
            help="replay into this rig (name or TOML, e.g. one prctl identify wrote) "
            "instead of the run's own",
        ),
    ] = None,
    out: Annotated[
        str | None,
        typer.Option(
            "--out",
            metavar="PATH",
            help="directory for compare.json and compare.png "
            "(default RUN_DIR/compare, -RIG with --rig, -PLANT with --plant)",
        ),
    ] = None,
) -> None:
    """Simulate the D/A volts a run wrote from its start pose; compare with what it measured."""
    import json

    import numpy as np
    from rich.console import Console

    from prctl.atomic import write_text_atomic
    from prctl.cli import options
    from prctl.cli.compare_view import joint_note, show_comparison
    from prctl.config import load_rig, with_plant
    from prctl.config_files import resolve_plant
    from prctl.figures.canvas import save_png
    from prctl.figures.joints import Simulated, joints_figure
    from prctl.records.reader import load_run, record_rig
    from prctl.replay import replay

    given_out = None if out is None else options.output_dir(out, "--out")
    record = load_run(run_dir)
    model = record_rig(record) if rig is None else load_rig(rig)
    label = f"{model.name} model"
    name = "compare" if rig is None else f"compare-{Path(model.source).stem}"
    if plant is not None:
        model = with_plant(model, plant)
        label = f"{model.name} + {resolve_plant(plant).stem}"
        name += f"-{resolve_plant(plant).stem}"
    directory = run_dir / name if given_out is None else given_out
    png = directory / "compare.png"
    path = directory / "compare.json"
    # A damaged record's huge values (1e308) come out off-scale, not as numpy's warnings
    with np.errstate(over="ignore", invalid="ignore"):
        replayed = replay(record, model)
        simulated = Simulated(label, replayed.t, replayed.joints)
        compared = replayed.comparison
        notes = {"theta_rad": joint_note(compared.theta), "xoa_m": joint_note(compared.xoa)}
        doc = {
            "run": str(run_dir),
            "plant": label,
            "plant_source": model.source,
            "dac_source": "samples.csv ao0_v, ao1_v (the D/A volts written each tick)",
            "ticks_recorded": int(record.samples["t_s"].size),
            "ticks_replayed": replayed.ticks_played,
            **compared.as_dict(),
            "figure": png.name,
        }
        try:
            save_png(joints_figure(record, simulated, notes), png)
            write_text_atomic(path, json.dumps(doc, indent=2) + "\n")
        except OSError as exc:
            raise options.write_error(exc, directory, "--out") from None
    show_comparison(replayed.comparison, label, Console())
    typer.echo(str(path))
