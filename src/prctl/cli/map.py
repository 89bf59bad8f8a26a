"""`prctl map`: where in the workspace the table lands, from a sweep of simulated moves."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from prctl.cli import options

if TYPE_CHECKING:
    from prctl.config import RigConfig
    from prctl.map.sweep import Executor, Sweep
    from prctl.plan.planner import Pose
    from prctl.records.schema import Mode

DEFAULT_GRID = 21
DEFAULT_SAMPLES = 20
MAX_JOBS = 256
MODES_HELP = "feedforward, pid or both (default both)"


def map_command(
    rig: Annotated[str, typer.Option("--rig", help=options.RIG_HELP)],
    board: Annotated[
        str | None,
        typer.Option("--board", help="sim:// URL of the plant (default the rig's board)"),
    ] = None,
    mode: Annotated[str, typer.Option("--mode", help=MODES_HELP)] = "both",
    grid: Annotated[
        int | None,
        typer.Option(
            "--grid",
            help=f"N x N set points over the reach region (default {DEFAULT_GRID})",
            metavar="N",
        ),
    ] = None,
    points: Annotated[
        str | None,
        typer.Option(
            "--points",
            help="CSV file of set points (header x,y; values like 3.5 mm, bare in inches)",
            metavar="FILE",
        ),
    ] = None,
    perturb: Annotated[
        str | None,
        typer.Option(
            "--perturb",
            help='motor tolerances of the plant, e.g. "theta.motor.Tc=±5%,xoa.motor.Ts=±3%"',
        ),
    ] = None,
    samples: Annotated[
        int | None,
        typer.Option(
            "--samples",
            help=f"perturbed plants drawn (default {DEFAULT_SAMPLES} with --perturb)",
            metavar="K",
        ),
    ] = None,
    seed: Annotated[int, typer.Option("--seed", help="seed of the perturbed draws")] = 0,
    out: Annotated[
        str, typer.Option("--out", help="directory for the figures and tables", metavar="DIR")
    ] = "map",
    unit: Annotated[str, typer.Option("--unit", help="figures' length unit: in or mm")] = "in",
    jobs: Annotated[
        int | None,
        typer.Option(
            "--jobs", help="processes playing the moves here (default one per CPU)", metavar="N"
        ),
    ] = None,
    scheduler: Annotated[
        str | None,
        typer.Option(
            "--scheduler",
            help="Dask scheduler (tcp://HOST:PORT) to play the moves on; needs prctl[cluster]",
        ),
    ] = None,
) -> None:
    """Map where the rig's table lands over its workspace: simulate the move to every set
    point of a grid (or a file) in virtual time, in feedforward and pid mode, and write a
    figure per mode, map.csv and map.json to DIR, and a summary line per mode.

    With --perturb, each set point is also played on K plants whose motor values are drawn
    from the given tolerances: robustness-MODE.png shows where the table survives them."""
    from prctl.errors import ConfigError
    from prctl.map.figure import LENGTH_UNITS

    config = options.rig(rig)
    modes = _modes(mode)
    if unit not in LENGTH_UNITS:
        raise ConfigError(f"unknown unit {unit!r}; choose in or mm", key="--unit")
    if samples is not None and perturb is None:
        raise ConfigError("--samples draws perturbed plants: give --perturb too", key="--samples")
    if grid is not None and points is not None:
        raise ConfigError("give --grid or --points, not both", key="--grid")
    if jobs is not None and not 1 <= jobs <= MAX_JOBS:
        raise ConfigError(f"--jobs must be from 1 to {MAX_JOBS}, got {jobs}", key="--jobs")
    if jobs is not None and scheduler is not None:
        raise ConfigError("--jobs is for this machine: the cluster's workers decide", key="--jobs")
    directory = options.output_dir(out, "--out")
    sweep = _sweep(config, board, modes, grid, points, perturb, samples, seed)
    parallel = _cpus() if jobs is None else jobs
    executor = _executor(scheduler, parallel)
    _run(
        sweep,
        executor,
        parallel if scheduler is None else 1,
        directory,
        unit,
        board or config.board,
    )


def _modes(text: str) -> tuple[Mode, ...]:
    if text.lower() == "both":
        return ("feedforward", "pid")
    return (options.mode(text),)


def _sweep(
    config: RigConfig,
    board: str | None,
    modes: tuple[Mode, ...],
    grid: int | None,
    points: str | None,
    perturb: str | None,
    samples: int | None,
    seed: int,
) -> Sweep:
    from prctl.map.perturb import draw_plants, parse_perturb, samples_count
    from prctl.map.sweep import Sweep
    from prctl.map.workspace import grid as grid_points
    from prctl.map.workspace import read_points

    plant, start = _plant_and_start(config, board)
    set_points = (
        read_points(Path(points))
        if points is not None
        else grid_points(config, grid or DEFAULT_GRID)
    )
    plants = [plant]
    if perturb is not None:
        tolerances = parse_perturb(perturb, plant)
        count = samples_count(DEFAULT_SAMPLES if samples is None else samples)
        plants += draw_plants(plant, tolerances, count, seed)
    return Sweep(config, plants, start, set_points, modes)


def _plant_and_start(config: RigConfig, board: str | None) -> tuple[RigConfig, Pose]:
    """The sim:// board's plant, and the start pose a run on it measures."""
    from prctl.boards.registry import open_board
    from prctl.boards.sim.options import parse_sim_options
    from prctl.clock import VirtualClock
    from prctl.errors import BoardUrlError
    from prctl.runner.abort import AbortRequest
    from prctl.runner.start import measure_start

    url = options.board_url(board, config)
    if url.scheme != "sim":
        raise BoardUrlError(
            f"prctl map simulates its moves: --board must be sim://, not {url.scheme}://"
        )
    sim = parse_sim_options(url, config)
    if sim.noise or sim.fault is not None:
        raise BoardUrlError(
            "prctl map plays the noise-free plant: drop noise= and fault= from the sim:// URL"
        )
    with open_board(url, config, VirtualClock()) as opened:
        start = measure_start(config, opened, AbortRequest()).pose
    return sim.plant, start


def _cpus() -> int:
    import os

    return max(1, len(os.sched_getaffinity(0)))


def _executor(scheduler: str | None, jobs: int) -> Executor:
    from prctl.map.sweep import process_executor

    if scheduler is None:
        return process_executor(jobs)
    from prctl.map.cluster import dask_executor

    return dask_executor(scheduler)


def _run(
    sweep: Sweep, executor: Executor, parallel: int, directory: Path, unit: str, board: str
) -> None:
    from prctl.map.figure import map_figure, robustness_figure
    from prctl.map.progress import ProgressLine
    from prctl.map.report import rows, summaries, tolerance_counts
    from prctl.map.sweep import plan_points, sweep_moves
    from prctl.map.table import write_csv, write_json

    planned = plan_points(sweep)
    total = len(planned.reachable) * len(sweep.plants) * len(sweep.modes)
    progress = ProgressLine(total)
    outcomes = sweep_moves(sweep, planned, executor, progress.update, parallel)
    progress.close()
    table = rows(sweep, planned, outcomes)
    modes = summaries(sweep, outcomes)
    unreachable = len(sweep.points) - len(planned.reachable)
    samples = len(sweep.plants) - 1
    lines = [m.line(unreachable, samples) for m in modes]
    tolerance = tolerance_counts(sweep.rig)
    try:
        written = []
        for mode in sweep.modes:
            mine = [r for r in table if r["mode"] == mode]
            written.append(
                map_figure(
                    sweep.rig,
                    mode,
                    mine,
                    unit,
                    min(tolerance.values()),
                    directory / f"map-{mode}.png",
                )
            )
            if samples:
                written.append(
                    robustness_figure(
                        sweep.rig, mode, mine, unit, directory / f"robustness-{mode}.png"
                    )
                )
        written.append(write_csv(directory / "map.csv", table))
        header: dict[str, object] = {
            "rig": sweep.rig.name,
            "board": board,
            "modes": list(sweep.modes),
            "points": len(sweep.points),
            "perturbed_plants": samples,
            "tolerance_counts": tolerance,
            "summary": lines,
        }
        written.append(write_json(directory / "map.json", header, table))
    except OSError as exc:
        raise options.write_error(exc, directory, "--out") from None
    for line in lines:
        typer.echo(line)
    for path in written:
        typer.echo(str(path))
