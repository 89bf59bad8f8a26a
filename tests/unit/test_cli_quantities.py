"""Hostile quantities on the command line and in `sim://` options: exit 2, one line, fast."""

from __future__ import annotations

import time
from pathlib import Path

import pytest

from tests.unit.cli import one_error_line, prctl

#: generous, for a loaded 2-core machine: the refusal itself takes microseconds
TIMEOUT_S = 20


@pytest.mark.parametrize(
    ("option", "text", "reason"),
    [
        ("--x", "9**9**9 in", "no arithmetic"),  # pint: a hang
        ("--x", "10**3000000 in", "no arithmetic"),  # pint: a traceback
        ("--y", "10**1000000 in", "no arithmetic"),
        ("--x", "7" * 65536, "longer than 64 characters"),  # pint: over 30 s
        ("--x", "1e309 in", "the number is not finite"),
        ("--from-theta", "1 rad**9", "power 9 is outside"),
        ("--move-time", "2**2**2**2 s", "no arithmetic"),
    ],
)
def test_plan_refuses_a_hostile_quantity_in_one_line(
    tmp_path: Path, option: str, text: str, reason: str
) -> None:
    args = {"--x": "0.1378", "--y": "0.1378"} | {option: text}
    start = time.monotonic()
    result = prctl(
        "plan", "--rig", "prototype", *[a for kv in args.items() for a in kv],
        "--out", tmp_path / "out", timeout=TIMEOUT_S,
    )  # fmt: skip
    assert time.monotonic() - start < TIMEOUT_S
    assert result.returncode == 2
    line = one_error_line(result)
    assert line.startswith(f"error: {option}: cannot read ")
    assert reason in line
    assert len(line) < 300
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(
    ("query", "reason"),
    [
        ("noise=1e308", "noise must be from 0 to 1 V, got '1e308'"),  # was a traceback
        ("noise=9**9**9", "no arithmetic"),
        ("theta=10**400 rad", "no arithmetic"),
        ("xoa=" + "1" * 5000, "longer than 64 characters"),
        ("at=1e999&fault=stall", "the number is not finite"),
        ("seed=" + "9" * 5000, "seed must be a whole number from 0 to"),
    ],
)
def test_run_refuses_hostile_sim_options_in_one_line(
    tmp_path: Path, query: str, reason: str
) -> None:
    runs = tmp_path / "runs"
    result = prctl(
        "run", "--rig", "prototype", "--x", "0.1378", "--y", "0.1378", "--yes",
        "--virtual-time", "--board", f"sim://?{query}", "--runs-dir", runs, timeout=TIMEOUT_S,
    )  # fmt: skip
    assert result.returncode == 2
    line = one_error_line(result)
    assert line.startswith("error: board URL 'sim://?")
    assert reason in line
    assert len(line) < 600  # the expected form is quoted in full
    assert not runs.exists() or not any(runs.iterdir())
