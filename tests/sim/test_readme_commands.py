"""Every shell command the READMEs show runs as written, on the simulated board.

The commands are the lines of the code blocks (indented, or fenced as `sh`) of README.md,
hal/README.md and systemd/README.md. Each runs, in the order shown and one shell per
block, in a directory laid out like a fresh clone (the checkout's files linked in, its
own `runs/`), with this venv as `.venv` and on PATH (the docs' bare `prctl` is the
installed one). The exceptions, each for a reason, are in ALLOWED: root on the lab PC,
the running service, systemd as init. Those are still checked to be valid shell naming
files the checkout has. README.md's two newcomer commands are the other exceptions:
creating a venv and running this whole suite from inside it are left to `.ci/run`, which
does both; the first command's move is run here (with `--virtual-time`), the second is
checked to be the line `.ci/run` runs.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

#: every README command, run as written
pytestmark = pytest.mark.slow

ROOT = Path(__file__).parents[2]
DOCS = ("README.md", "hal/README.md", "systemd/README.md")
#: (doc, how the command starts, why it is not run here)
ALLOWED = (
    ("hal/README.md", "sudo ", "root: it installs onto the lab PC"),
    ("systemd/README.md", "sudo ", "root: it installs onto the lab PC"),
    ("systemd/README.md", "prctl status ", "needs the running service (its step 3)"),
    ("systemd/README.md", "prctl move ", "needs the running service (its step 3)"),
    ("systemd/README.md", "prctl abort ", "needs the running service (its step 3)"),
    ("systemd/README.md", "systemctl ", "needs systemd as init and the installed units"),
    ("systemd/README.md", "journalctl ", "needs systemd as init and the installed units"),
)
INSTALL_AND_MOVE = (
    "python3 -m venv .venv && .venv/bin/pip install -e . && "
    ".venv/bin/prctl run --rig prototype --board sim:// --yes"
)
TESTS = ".venv/bin/pip install -q -e '.[dev]' && .venv/bin/python -m pytest -q"
#: the checkout's own directories a command may name (checked to exist)
REPO_PATH = re.compile(r"(?<![\w/.])((?:hal|systemd|scripts|configs|docs|src)/[\w@./-]+)")
COMMAND_TIMEOUT_S = 600


@dataclass(frozen=True)
class Block:
    doc: str
    line: int
    commands: tuple[str, ...]


def code_blocks(doc: str) -> list[Block]:
    """The shell blocks of `doc`: indented after a blank line, or fenced as sh/shell/bash."""
    lines = (ROOT / doc).read_text().splitlines()
    blocks: list[Block] = []
    current: list[str] = []
    start = 0
    fence: str | None = None
    for number, text in enumerate([*lines, ""], start=1):
        if fence is not None:
            if text.startswith("```"):
                if fence in ("sh", "shell", "bash") and current:
                    blocks.append(Block(doc, start, tuple(current)))
                fence, current = None, []
            elif text.strip():
                current.append(text)
            continue
        if text.startswith("```"):
            fence, start, current = text[3:].strip(), number, []
        elif text.startswith("    ") and (current or not lines[number - 2].strip()):
            if not current:
                start = number
            current.append(text[4:])
        elif current:
            blocks.append(Block(doc, start, tuple(current)))
            current = []
    return blocks


def allowed(doc: str, command: str) -> str | None:
    return next((why for d, start, why in ALLOWED if d == doc and command.startswith(start)), None)


@pytest.fixture
def clone(tmp_path: Path) -> Path:
    """A directory that looks like the checkout: its files linked in, this venv as .venv."""
    root = tmp_path / "prctl"
    root.mkdir()
    for entry in ROOT.iterdir():
        if entry.name not in (".venv", ".git", "runs") and not entry.name.endswith(".egg-info"):
            (root / entry.name).symlink_to(entry)
    (root / ".venv").symlink_to(Path(sys.prefix))
    return root


def run_block(clone: Path, commands: tuple[str, ...]) -> subprocess.CompletedProcess[str]:
    """One shell for the block, stopping at the first command that fails and naming it."""
    script = "set -eo pipefail\ntrap 'echo \"failed: $BASH_COMMAND\" >&2' ERR\n"
    script += "\n".join(commands) + "\n"
    # the shipped configs, as on a fresh clone, whatever the test's environment points at
    env = {key: value for key, value in os.environ.items() if key != "PRCTL_CONFIG_DIR"}
    env["PATH"] = f"{clone / '.venv' / 'bin'}:{env['PATH']}"
    return subprocess.run(
        ["bash", "-c", script],
        cwd=clone,
        env=env,
        capture_output=True,
        text=True,
        timeout=COMMAND_TIMEOUT_S,
        check=False,
    )


def test_the_docs_show_commands_and_the_newcomer_blocks_are_first() -> None:
    readme = code_blocks("README.md")
    assert readme[0].commands == (INSTALL_AND_MOVE,)
    assert readme[1].commands == (TESTS,)
    assert sum(len(block.commands) for doc in DOCS for block in code_blocks(doc)) > 30


def test_every_command_not_run_here_is_allowed_for_a_reason_and_is_valid_shell() -> None:
    used = set()
    for doc in DOCS:
        for block in code_blocks(doc):
            for command in block.commands:
                why = allowed(doc, command)
                if why is None:
                    continue
                used.add(next(a for a in ALLOWED if a[0] == doc and command.startswith(a[1])))
                subprocess.run(["bash", "-n", "-c", command], check=True, timeout=30)
                for path in REPO_PATH.findall(command):
                    assert (ROOT / path).exists(), f"{doc}:{block.line}: {command}: no {path}"
    assert used == set(ALLOWED), "an ALLOWED entry matches no command: drop it"


def runnable() -> list[Block]:
    """Each block's commands that are run here (README.md's newcomer blocks apart)."""
    blocks = []
    for doc in DOCS:
        for block in code_blocks(doc)[2 if doc == "README.md" else 0 :]:
            commands = tuple(c for c in block.commands if allowed(doc, c) is None)
            if commands:
                blocks.append(Block(doc, block.line, commands))
    return blocks


def test_the_commands_run_here_are_readme_s_and_prctl_boards() -> None:
    docs = [block.doc for block in runnable()]
    assert docs.count("README.md") >= 1
    assert ("hal/README.md", ("prctl boards",)) in [(b.doc, b.commands) for b in runnable()]


@pytest.mark.parametrize("block", runnable(), ids=lambda b: f"{b.doc}:{b.line}")
def test_each_block_runs_as_written(block: Block, clone: Path) -> None:
    result = run_block(clone, block.commands)
    assert result.returncode == 0, f"{block.doc}:{block.line}\n{result.stderr[-3000:]}"


def test_the_first_newcomer_command_moves_the_simulated_rig(clone: Path) -> None:
    move = INSTALL_AND_MOVE.split(" && ")[-1]
    assert move.startswith(".venv/bin/prctl run ")
    result = run_block(clone, (f"{move} --virtual-time",))
    assert result.returncode == 0, result.stderr[-3000:]
    run_dir = clone / result.stdout.strip().splitlines()[-1]
    assert run_dir.parent == clone / "runs"
    assert json.loads((run_dir / "meta.json").read_text())["status"] == "completed"


def test_the_test_command_is_the_one_ci_runs() -> None:
    assert f"\n{TESTS}\n" in (ROOT / ".ci" / "run").read_text()
