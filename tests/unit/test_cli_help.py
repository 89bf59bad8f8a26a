"""The command line's conventions: `-h` and `--version`, flags, usage lines, refusals first."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

import prctl
from tests.unit.cli import one_error_line
from tests.unit.cli import prctl as run_prctl

COMMANDS = (
    "plan", "check-config", "run", "boards", "zero", "plot", "compare", "serve", "move",
    "status", "abort", "map",
)  # fmt: skip


def test_version_prints_the_version() -> None:
    result = run_prctl("--version")
    assert result.returncode == 0
    assert result.stdout == f"prctl {prctl.__version__}\n"


@pytest.mark.parametrize("command", COMMANDS)
def test_every_command_has_h_and_a_usage_line_in_capitals(command: str) -> None:
    result = run_prctl(command, "-h")
    assert result.returncode == 0, result.stderr
    usage = next(line for line in result.stdout.splitlines() if "Usage:" in line)
    assert "{" not in usage and not re.search(r"\b[a-z_]+\b$", usage.strip()), usage
    assert "<bool>" not in result.stdout
    assert result.stdout == run_prctl(command, "--help").stdout


def test_arguments_read_as_the_readme_writes_them() -> None:
    plot, check = run_prctl("plot", "-h").stdout, run_prctl("check-config", "-h").stdout
    assert re.search(r"prctl plot \[OPTIONS\] RUN_DIR *$", plot, re.M), plot
    assert re.search(r"prctl check-config \[OPTIONS\] RIG *$", check, re.M), check


def test_help_text_wraps_at_the_terminals_width_not_the_docstrings() -> None:
    """A docstring's line breaks would leave one-word lines in the help at 80 columns."""
    import os
    import subprocess
    import sys

    env = {**os.environ, "COLUMNS": "80"}
    out = subprocess.run(
        [sys.executable, "-m", "prctl", "move", "-h"], capture_output=True, text=True, env=env
    ).stdout
    text = [line.strip() for line in out.splitlines() if line.strip()]
    description = text[text.index(next(t for t in text if t.startswith("Exit 0"))) :][:3]
    assert all(len(line) > 40 for line in description[:-1]), description


def test_a_bad_board_url_is_refused_before_anything_is_measured(tmp_path: Path) -> None:
    result = run_prctl(
        "run", "--rig", "prototype", "--board", "uldaq://?index=x", "--yes",
        "--runs-dir", tmp_path,
    )  # fmt: skip
    assert result.returncode == 2
    assert "index='x' is not a device number" in one_error_line(result)
    assert result.stdout == ""  # no "measuring the start pose"


def test_modes_are_case_insensitive(tmp_path: Path) -> None:
    result = run_prctl(
        "run", "--rig", "prototype", "--board", "sim://", "--yes", "--virtual-time",
        "--mode", "PID", "--runs-dir", tmp_path,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert "mode pid, " in result.stdout
    wrong = run_prctl("run", "--rig", "prototype", "--mode", "pd", "--yes")
    assert wrong.returncode == 2
    assert one_error_line(wrong) == "error: --mode: unknown mode 'pd'; choose feedforward or pid"
