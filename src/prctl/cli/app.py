"""The `prctl` application: registers each command and turns errors into exit codes.

Command modules import only typer at the top, so `prctl --help` stays fast; numpy,
pint and the board backends are imported inside the commands that need them.
"""

from __future__ import annotations

import sys
import warnings

import typer

from prctl.cli.abort import abort
from prctl.cli.boards import boards
from prctl.cli.check_config import check_config
from prctl.cli.compare import compare
from prctl.cli.move import move
from prctl.cli.plan import plan
from prctl.cli.plot import plot
from prctl.cli.run import run
from prctl.cli.serve import serve
from prctl.cli.status import status
from prctl.cli.zero import zero

app = typer.Typer(
    name="prctl",
    help="Real-time DAQ controller for the two-axis prismatic-revolute manipulator.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)
app.command("plan")(plan)
app.command("check-config")(check_config)
app.command("run")(run)
app.command("boards")(boards)
app.command("zero")(zero)
app.command("plot")(plot)
app.command("compare")(compare)
app.command("serve")(serve)
app.command("move")(move)
app.command("status")(status)
app.command("abort")(abort)


def _one_line_warning(message: Warning | str, *_where: object, **_kw: object) -> None:
    print(f"warning: {message}", file=sys.stderr)


def main() -> None:
    from prctl.cli.streams import guard_standard_streams
    from prctl.errors import EXIT_INTERRUPTED, PrctlError

    guard_standard_streams()
    warnings.showwarning = _one_line_warning
    try:
        app()
    except PrctlError as exc:
        print(f"error: {exc}", file=sys.stderr)
        sys.exit(exc.exit_code)
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        sys.exit(EXIT_INTERRUPTED)
