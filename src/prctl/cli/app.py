"""The `prctl` application: registers each command and turns errors into exit codes.

Command modules import only typer at the top, so `prctl --help` stays fast; numpy,
pint and the board backends are imported inside the commands that need them.
"""

from __future__ import annotations

import inspect
import sys
import warnings
from typing import Annotated, Any

import typer
from typer.core import TyperCommand, TyperGroup

from prctl.cli.abort import abort
from prctl.cli.boards import boards
from prctl.cli.check_config import check_config
from prctl.cli.compare import compare
from prctl.cli.identify import identify
from prctl.cli.map import map_command
from prctl.cli.move import move
from prctl.cli.plan import plan
from prctl.cli.plot import plot
from prctl.cli.run import run
from prctl.cli.serve import serve
from prctl.cli.status import status
from prctl.cli.tune import tune
from prctl.cli.zero import zero


def _unwrapped(doc: str) -> str:
    """A docstring as help text: its paragraphs kept, its source line breaks dropped, so
    the help wraps at the terminal's width instead of at the docstring's."""
    paragraphs = inspect.cleandoc(doc).split("\n\n")
    return "\n\n".join(" ".join(p.split()) for p in paragraphs)


class _FlagsAreFlags:
    """A flag shows no value type in the help (`--yes`, not `--yes <bool>`)."""

    def get_params(self, ctx: Any) -> list[Any]:
        params: list[Any] = super().get_params(ctx)  # type: ignore[misc]
        for param in params:
            if getattr(param, "is_flag", False) and param.metavar is None:
                param.metavar = ""
        return params


class PrctlCommand(_FlagsAreFlags, TyperCommand):
    """A command whose usage line names its arguments as the README does (`RIG`,
    `RUN_DIR`; typer's own writes `{rig}`)."""

    def collect_usage_pieces(self, ctx: Any) -> list[str]:
        pieces = ["[OPTIONS]"]
        for param in self.get_params(ctx):
            if param.param_type_name == "argument":
                name = param.display_name_raw.upper()
                pieces.append(name if param.required else f"[{name}]")
        return pieces


class PrctlGroup(_FlagsAreFlags, TyperGroup):
    pass


app = typer.Typer(
    name="prctl",
    cls=PrctlGroup,
    help="Real-time DAQ controller for the two-axis prismatic-revolute manipulator.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    # help_option_names is inherited by every command's context, so `prctl run -h` works
    context_settings={"help_option_names": ["-h", "--help"]},
)


def _print_version(value: bool) -> None:
    if value:
        from prctl import __version__

        typer.echo(f"prctl {__version__}")
        raise typer.Exit()


@app.callback()
def _options(
    _version: Annotated[
        bool,
        typer.Option(
            "--version", help="print the version and exit", is_eager=True, callback=_print_version
        ),
    ] = False,
) -> None:
    """Real-time DAQ controller for the two-axis prismatic-revolute manipulator."""


for _name, _command in (
    ("plan", plan),
    ("check-config", check_config),
    ("tune", tune),
    ("run", run),
    ("boards", boards),
    ("zero", zero),
    ("plot", plot),
    ("compare", compare),
    ("identify", identify),
    ("map", map_command),
    ("serve", serve),
    ("move", move),
    ("status", status),
    ("abort", abort),
):
    app.command(_name, cls=PrctlCommand, help=_unwrapped(_command.__doc__ or ""))(_command)


def _one_line_warning(message: Warning | str, *_where: object, **_kw: object) -> None:
    print(f"warning: {message}", file=sys.stderr)


def main() -> None:
    from typer._click.exceptions import NoArgsIsHelpError

    from prctl.cli.streams import guard_standard_streams
    from prctl.errors import (
        EXIT_ABORTED,
        EXIT_BAD_INPUT,
        EXIT_INTERRUPTED,
        PrctlError,
    )
    from prctl.text import printable

    guard_standard_streams()
    warnings.showwarning = _one_line_warning
    try:
        # Not standalone, so that a usage error reaches us rather than typer's usage box.
        code = app(standalone_mode=False)
    except NoArgsIsHelpError as exc:
        # a bare `prctl` asks for the help, not a refusal
        exc.show()
        sys.exit(exc.exit_code)
    except typer.TyperException as exc:
        # "Missing option", "No such option", a bad choice: one line like every refusal
        print(f"error: {printable(' '.join(exc.format_message().split()))}", file=sys.stderr)
        sys.exit(EXIT_BAD_INPUT)
    except PrctlError as exc:
        print(f"error: {printable(str(exc))}", file=sys.stderr)
        sys.exit(exc.exit_code)
    except OSError as exc:
        # A disk or file that failed where no command expected it (a full disk under a
        # record's identify.json): a fault, one line, not a traceback
        where = "" if exc.filename is None else f" ({exc.filename})"
        print(f"error: {printable(f'{exc.strerror or exc}{where}')}", file=sys.stderr)
        sys.exit(EXIT_ABORTED)
    except (KeyboardInterrupt, typer.Abort):
        print("interrupted", file=sys.stderr)
        sys.exit(EXIT_INTERRUPTED)
    sys.exit(code if isinstance(code, int) else 0)
