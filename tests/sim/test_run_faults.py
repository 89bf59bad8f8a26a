"""Every way a move on the simulator can end badly (docs/design.md §9): exit code, zeroed
outputs, and the record up to the fault; signals and SIGKILL in real time."""

from __future__ import annotations

import signal
import subprocess
import time
import warnings
from datetime import datetime
from pathlib import Path

import numpy as np
import pytest

from prctl.records.listing import outcome_from_record
from prctl.records.reader import load_run
from tests.sim.faults import FAULT_ENDS, FaultEnd
from tests.sim.runs import (
    LONG_MOVE,
    LONG_POINT,
    RUN,
    SHORT_MOVE,
    STOP_SIGNALS,
    LiveRun,
    meta,
    run_cli,
    samples,
)
from tests.unit.cli import one_error_line

#: wall-time moves with faults
pytestmark = pytest.mark.slow

FAULT_AT_S = 1.0  # after the board opens; in virtual time the loop starts 10 ms later


@pytest.mark.parametrize("end", FAULT_ENDS, ids=lambda end: end.fault)
def test_a_fault_aborts_with_the_record_up_to_it(tmp_path: Path, end: FaultEnd) -> None:
    board = f"sim://?fault={end.fault}&at={FAULT_AT_S}"
    result, run_dir = run_cli(tmp_path, "--virtual-time", "--board", board)
    assert result.returncode == 1, result.stderr
    assert run_dir is not None
    m = meta(run_dir)
    assert m["status"] == end.status and m["reason"].startswith(end.reason), m["reason"]
    assert m["reason"].splitlines()[0] in result.stdout  # the summary says why
    s = samples(run_dir)
    assert len(s["t_s"]) == m["timing"]["ticks"] > 50
    # every tick up to the fault is recorded, and none long after it
    assert s["t_s"][-1] >= FAULT_AT_S - 0.02
    assert s["t_s"][-1] < FAULT_AT_S + 1.0
    assert np.all(np.isfinite(s["ao0_v"][:-1]))
    # the legacy A/D files hold the played ticks
    assert len(np.loadtxt(run_dir / "legacy" / "ch1.txt")) == np.isfinite(s["ao0_v"]).sum()
    assert m["outputs_zeroed"] is end.zeroed  # the record says when the 0 V was refused
    if not end.zeroed:
        assert "outputs zeroed: NO" in result.stdout


def test_a_single_stall_is_survived_and_counted(tmp_path: Path) -> None:
    result, run_dir = run_cli(tmp_path, "--virtual-time", "--board", "sim://?fault=stall&at=1")
    assert result.returncode == 0, result.stderr
    assert run_dir is not None
    m = meta(run_dir)
    assert m["status"] == "completed" and m["outputs_zeroed"] is True
    assert m["timing"]["overruns"] == 1
    assert m["timing"]["skipped_periods"] >= 1
    assert abs(m["error_pu"]["x"]) < 0.05 and abs(m["error_pu"]["y"]) < 0.05


@pytest.mark.parametrize(
    ("signum", "code"),
    [(signum, 130 if signum == signal.SIGINT else 1) for signum in STOP_SIGNALS],
)
def test_a_signal_mid_move_stops_it_with_the_record_kept(
    tmp_path: Path, patient_rig: str, signum: signal.Signals, code: int
) -> None:
    run = LiveRun(tmp_path, *LONG_MOVE, rig=patient_rig, point=LONG_POINT)
    run_dir = run.wait_for_loop()
    time.sleep(0.5)
    run.signal(signum)
    returncode, out, err = run.finish()
    assert returncode == code, err
    m = meta(run_dir)
    assert m["status"] == "aborted" and m["reason"] == f"{signum.name} received"
    assert m["outputs_zeroed"] is True
    s = samples(run_dir)
    # stopped mid-move at a tick boundary, every tick before it on disk: each period
    # either ran or, a loaded machine's stall past it, was skipped and counted
    assert 0 < len(s["t_s"]) == m["timing"]["ticks"] < 1_000
    assert s["k"][0] == 0 and np.all(np.diff(s["k"]) >= 1)
    assert np.sum(np.diff(s["k"]) - 1) <= m["timing"]["skipped_periods"]
    assert str(run_dir) in out and f"aborted: {signum.name} received" in out


@pytest.mark.parametrize(
    "shell",
    [
        'set -o pipefail; "$@" | head -1',  # the reader goes away mid-move
        '"$@" >&-',  # stdout closed from the start
        '"$@" 2>&-',  # stderr closed
        '"$@" 2>&1 >&- | true',  # stderr a pipe nobody reads, stdout closed
    ],
)
def test_a_closed_or_broken_stdout_or_stderr_leaves_the_move_alone(
    tmp_path: Path, patient_rig: str, shell: str
) -> None:
    command = [*RUN, "--rig", patient_rig, *LONG_POINT, "--yes", "--runs-dir", str(tmp_path)]
    # the view's lines go on meeting the closed or broken stream throughout a move that
    # outlasts the reader's going
    command += SHORT_MOVE
    result = subprocess.run(
        ["bash", "-c", shell, "prctl", *command],
        stdin=subprocess.DEVNULL,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    assert "Traceback" not in result.stderr and "Error" not in result.stderr, result.stderr
    (run_dir,) = tmp_path.iterdir()
    m = meta(run_dir)
    assert m["status"] == "completed" and m["outputs_zeroed"] is True
    timing = m["timing"]
    # every planned tick ran or, a period late, was skipped (counted)
    assert (
        timing["ticks"] + timing["skipped_periods"]
        == timing["table_ticks"] + timing["settle_ticks"]
    )


def test_a_killed_run_leaves_all_but_its_last_second(tmp_path: Path, patient_rig: str) -> None:
    # In real time, so that "a second" is the writer's. What is tested is the record a
    # kill leaves, not the loop's timing: a patient rig, so that a loaded test machine
    # never ends the move before the kill does.
    run = LiveRun(tmp_path / "runs", "--move-time", "10", rig=patient_rig, point=LONG_POINT)
    run_dir = run.wait_for_loop()
    time.sleep(2.5)
    assert outcome_from_record(run_dir) is None  # the move runs: no outcome yet
    run.signal(signal.SIGKILL)
    killed = datetime.now().astimezone()
    run.finish()
    m = meta(run_dir)
    assert m["status"] == "running" and m["outputs_zeroed"] is False, m["reason"]
    started = datetime.fromisoformat(m["times"]["started"])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # a kill mid-write may cut the last row
        s = load_run(run_dir).samples
    ran_s = (killed - started).total_seconds()
    assert s["t_s"][-1] > ran_s - 1.0 - 0.1  # at most a second lost (+ the loop's lead)
    assert np.all(np.diff(s["k"]) >= 1)
    # Its process gone, readers show the record `running` no more.
    found = outcome_from_record(run_dir)
    assert found is not None and found["status"] == "interrupted" and found["exit_code"] == 1
    assert found["summary"][0] == (
        "interrupted: the process recording the move ended before the move did"
    )


def test_a_non_interactive_stdin_without_yes_is_refused(tmp_path: Path) -> None:
    from tests.unit.cli import prctl

    result = prctl("run", "--rig", "prototype", "--x", "0.1", "--y", "0.1", "--runs-dir", tmp_path)
    assert result.returncode == 2
    assert "--yes" in one_error_line(result)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    ("args", "names"),
    [
        (("--y", "2"), "out of reach"),
        (("--mode", "bang-bang"), "--mode"),
        (("--rt-priority", "0"), "--rt-priority"),
        (("--board", "sim://?fault=melt"), "unknown fault"),
        (("--board", "uldaq://"), "--virtual-time"),  # simulated time is for sim:// only
    ],
)
def test_bad_input_exits_2_before_anything_moves(
    tmp_path: Path, args: tuple[str, ...], names: str
) -> None:
    from tests.unit.cli import prctl

    base = {"--x": "0.1", "--y": "0.1"}
    extra = dict(zip(args[::2], args[1::2], strict=True))
    merged = [item for pair in (base | extra).items() for item in pair]
    result = prctl(
        "run", "--rig", "prototype", *merged, "--yes", "--virtual-time", "--runs-dir", tmp_path
    )
    assert result.returncode == 2, result.stdout + result.stderr
    assert names in one_error_line(result)
    assert not tmp_path.exists() or list(tmp_path.iterdir()) == []
