"""`prctl plan`: the table of a move, computed without hardware."""

from __future__ import annotations

from typing import Annotated

import typer

from prctl.cli import options


def plan(
    rig: Annotated[str, typer.Option("--rig", help=options.RIG_HELP)],
    out: Annotated[
        str, typer.Option("--out", help="directory for table.csv and legacy/", metavar="PATH")
    ],
    x: Annotated[str | None, typer.Option("--x", help=options.X_HELP)] = None,
    y: Annotated[str | None, typer.Option("--y", help=options.Y_HELP)] = None,
    from_theta: Annotated[
        str | None,
        typer.Option("--from-theta", help="start theta (default 0); " + options.ANGLE_HELP),
    ] = None,
    from_xoa: Annotated[
        str | None,
        typer.Option(
            "--from-xoa", help="start xoa (default the rig's home); " + options.LENGTH_HELP
        ),
    ] = None,
    move_time: Annotated[
        str | None,
        typer.Option("--move-time", help="move time (default the rig's); " + options.TIME_HELP),
    ] = None,
    coupled: Annotated[
        bool, typer.Option("--coupled", help="add the link dynamics (seed A.32) to the feedforward")
    ] = False,
) -> None:
    """Plan a move and compute its command table; writes DIR/table.csv and DIR/legacy/."""
    from prctl.plan.moveplan import home_pose, plan_table
    from prctl.plan.planner import Pose
    from prctl.records.tablefile import save_table

    directory = options.output_dir(out, "--out")
    config = options.rig(rig)
    point = options.picture_point(x, y, config)
    home = home_pose(config)
    start = Pose(
        theta=home.theta if from_theta is None else options.angle(from_theta, "--from-theta"),
        xoa=home.xoa if from_xoa is None else options.length(from_xoa, "--from-xoa"),
    )
    table = plan_table(
        config,
        start,
        point.x_m,
        point.y_m,
        move_time=None if move_time is None else options.move_time(move_time),
        coupled=coupled,
    )
    try:
        save_table(directory, table)
    except OSError as exc:
        raise options.write_error(exc, directory, "--out") from None
    tr = table.trajectory
    typer.echo(point.describe())
    typer.echo(
        f"planned {tr.ticks} samples over {tr.t[-1]:.2f} s: theta {tr.theta[0]:+.5f} -> "
        f"{tr.theta[-1]:+.5f} rad, xoa {tr.xoa[0]:.5f} -> {tr.xoa[-1]:.5f} m; "
        f"{table.clipped} D/A samples clipped"
    )
    typer.echo(str(directory))
