"""README.md's example of `prctl run` is what `prctl run` prints, line for line.

The example (a fenced `text` block starting with `$ prctl run`) shows the operator the
confirmation and the closing summary; a change to either in the code must show up in the
README too. On simulated time with the default noise-free board every figure in it is
reproducible, except the run directory's time stamp, which is checked by its form.
"""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

from tests.sim.test_terminal import Terminal

#: whole moves through the command line
pytestmark = pytest.mark.slow

ROOT = Path(__file__).parents[2]
PROMPT_END = "[y/N]: "
RUN_DIR = re.compile(r"runs/\d{8}-\d{6}-prototype")


def readme_example() -> tuple[list[str], list[str]]:
    """The example's command (argv) and the lines shown below it."""
    text = (ROOT / "README.md").read_text()
    found = re.search(r"^```text\n\$ (prctl run [^\n]*)\n(.*?)^```$", text, re.M | re.S)
    assert found, "README.md has no ```text block starting with `$ prctl run`"
    return shlex.split(found.group(1)), found.group(2).splitlines()


def test_the_readme_example_shows_a_prompt_that_ends_in_a_question() -> None:
    _, shown = readme_example()
    prompts = [line for line in shown if PROMPT_END in line]
    assert len(prompts) == 1 and prompts[0].endswith(f"{PROMPT_END}y"), prompts


def test_the_prompt_is_what_prctl_run_asks_in_a_terminal(tmp_path: Path) -> None:
    argv, shown = readme_example()
    asked = next(i for i, line in enumerate(shown) if PROMPT_END in line)
    command = (sys.executable, "-m", "prctl", *argv[1:], "--runs-dir", str(tmp_path))
    term = Terminal(command, 100)
    try:
        term.read_until(PROMPT_END.encode())
        before = term.lines(term.output)
        term.type("n\n")
        code = term.finish()
    finally:
        term.close()
    # the README shows the answer typed; the terminal, before it, the question alone
    assert before == [*shown[:asked], shown[asked].removesuffix("y")]
    assert code == 2, "declining is exit 2: nothing moved"


def test_the_summary_is_what_prctl_run_prints(tmp_path: Path) -> None:
    argv, shown = readme_example()
    env = {key: value for key, value in os.environ.items() if key != "PRCTL_CONFIG_DIR"}
    result = subprocess.run(
        [sys.executable, "-m", "prctl", *argv[1:], "--yes"],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert result.returncode == 0, result.stderr[-3000:]
    printed = result.stdout.splitlines()
    expected = [line for line in shown if PROMPT_END not in line]
    assert printed[:-1] == expected[:-1]
    assert RUN_DIR.fullmatch(printed[-1]) and RUN_DIR.fullmatch(expected[-1]), printed[-1]
