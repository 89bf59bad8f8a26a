"""`prctl run` on the simulator in virtual time: the thesis's moves, the record, pid mode."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

from prctl.records.legacy import AD_FILES, TABLE_FILES
from prctl.records.schema import COLUMNS
from tests.sim.runs import INCH, PROTOTYPE_MOVE, meta, run_cli, samples
from tests.unit.cli import one_error_line, prctl

#: wall-time moves
pytestmark = pytest.mark.slow

TABLE_TICKS, SETTLE_TICKS = 361, 100


@pytest.mark.parametrize(
    ("rig", "x"),
    [("prototype", "0.1378"), ("model", "1")],  # the thesis's set points (x = y)
)
def test_the_thesis_moves_land_within_two_percent(tmp_path: Path, rig: str, x: str) -> None:
    result, run_dir = run_cli(tmp_path, "--virtual-time", rig=rig, x=x, y=x)
    assert result.returncode == 0, result.stderr
    assert run_dir is not None and run_dir.parent == tmp_path
    m = meta(run_dir)
    assert (m["status"], m["rig"], m["board"], m["mode"]) == (
        "completed",
        rig,
        "sim://",
        "feedforward",
    )
    assert m["target"] == {
        "x_m": pytest.approx(float(x) * INCH),
        "y_m": pytest.approx(float(x) * INCH),
        "x": x,
        "y": x,
    }
    assert abs(m["error_pu"]["x"]) < 0.02 and abs(m["error_pu"]["y"]) < 0.02
    assert m["outputs_zeroed"] is True
    assert m["timing"]["ticks"] == TABLE_TICKS + SETTLE_TICKS
    assert m["timing"]["overruns"] == 0
    # the summary names the outcome and the record
    assert "completed" in result.stdout and "error per unit" in result.stdout
    s = samples(run_dir)
    assert list(s) == list(COLUMNS)
    assert len(s["t_s"]) == TABLE_TICKS + SETTLE_TICKS
    assert np.all(np.diff(s["t_s"]) == pytest.approx(0.01))
    # the final pose is the settle's last samples, as the joints column says
    assert m["final"]["theta_rad"] == pytest.approx(np.mean(s["theta_rad"][-10:]))
    for name in TABLE_FILES + AD_FILES:
        column = np.loadtxt(run_dir / "legacy" / name)
        assert column.shape == (TABLE_TICKS,), name
    # ch1 and ch3 are the pot volts the joints came from
    assert np.loadtxt(run_dir / "legacy" / "ch1.txt") == pytest.approx(
        s["ai1_v"][:TABLE_TICKS], abs=1e-6
    )
    assert (run_dir / "table.csv").is_file()


def test_pid_lands_the_mismatched_prototype_where_the_feedforward_misses(
    tmp_path: Path,
) -> None:
    board = "sim://?plant=prototype-tables"
    ff, ff_dir = run_cli(tmp_path / "ff", "--virtual-time", "--board", board)
    pid, pid_dir = run_cli(tmp_path / "pid", "--virtual-time", "--board", board, "--mode", "pid")
    assert ff.returncode == 0 and pid.returncode == 0, ff.stderr + pid.stderr
    assert ff_dir is not None and pid_dir is not None
    ff_error, pid_error = meta(ff_dir)["error_pu"], meta(pid_dir)["error_pu"]
    assert max(abs(ff_error["x"]), abs(ff_error["y"])) > 0.1  # tens of percent
    assert abs(pid_error["x"]) < 0.01 and abs(pid_error["y"]) < 0.01
    assert meta(pid_dir)["mode"] == "pid"


@pytest.mark.parametrize(("answer", "code", "runs"), [("n", 2, 0), ("y", 0, 1)])
def test_the_operator_confirms_on_a_terminal(
    tmp_path: Path, answer: str, code: int, runs: int
) -> None:
    controller, terminal = os.openpty()  # stdin is a terminal: the move asks first
    try:
        process = subprocess.Popen(
            [
                *PROTOTYPE_MOVE,
                "--virtual-time",
                "--runs-dir",
                str(tmp_path),
            ],
            stdin=terminal,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        os.write(controller, f"{answer}\n".encode())
        out, err = process.communicate(timeout=60)
    finally:
        os.close(controller)
        os.close(terminal)
    assert process.returncode == code, err
    assert "planned: theta -0.07786 rad" in out
    assert "start the move on the simulated board to x 0.1378 in, y 0.1378 in? [y/N]" in out
    assert len(list(tmp_path.glob("*/meta.json"))) == runs
    if answer == "n":
        assert "nothing moved" in err


def test_the_operators_plain_command_plays_the_default_move(tmp_path: Path) -> None:
    """`prctl run --rig prototype` moves to TRQJOHN.C's 3.5 mm, as `--x 3.5mm --y 3.5mm`."""
    plain = ("run", "--rig", "prototype", "--board", "sim://", "--yes", "--virtual-time")
    default = prctl(*plain, "--runs-dir", tmp_path / "default")
    assert default.returncode == 0, default.stderr
    given, given_dir = run_cli(tmp_path / "given", "--virtual-time", x="3.5mm", y="3.5mm")
    assert given.returncode == 0, given.stderr
    default_dir = Path(default.stdout.strip().splitlines()[-1])
    assert meta(default_dir)["target"] == {
        "x_m": 3.5e-3,
        "y_m": 3.5e-3,
        "x": "3.5 mm",
        "y": "3.5 mm",
    }
    assert given_dir is not None
    for name in ("table.csv", *(f"legacy/{f}" for f in TABLE_FILES + AD_FILES)):
        assert (default_dir / name).read_bytes() == (given_dir / name).read_bytes(), name
    # the confirmation and the summary both name the default move
    said = "target: picture point x 3.5 mm, y 3.5 mm (the rig's default move)"
    assert default.stdout.count(said) == 2
    given_said = "target: picture point x 3.5mm, y 3.5mm (as given)"
    assert given.stdout.count(given_said) == 2
    # results in the unit the target was typed in
    assert "picture point reached: x 3.5" in default.stdout and " mm, y 3.5" in default.stdout


@pytest.mark.parametrize(("given", "missing"), [("--x", "--y"), ("--y", "--x")])
def test_run_refuses_one_coordinate_alone(tmp_path: Path, given: str, missing: str) -> None:
    result = prctl(
        "run", "--rig", "prototype", given, "3.5mm", "--yes", "--virtual-time",
        "--runs-dir", tmp_path,
    )  # fmt: skip
    assert result.returncode == 2
    assert one_error_line(result).startswith(f"error: {missing}: missing while {given} is given")
    assert not tmp_path.exists() or list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    ("args", "requested"),
    [((), 40), (("--rt-priority", "12"), 12), (("--no-rt",), None)],
)
def test_real_time_is_asked_for_by_default_in_real_time(
    tmp_path: Path, patient_rig: str, args: tuple[str, ...], requested: int | None
) -> None:
    # A short move in real time: the default asks for SCHED_FIFO 40 and mlockall.
    result, run_dir = run_cli(tmp_path, "--move-time", "0.2", *args, rig=patient_rig)
    assert result.returncode == 0, result.stderr
    assert run_dir is not None
    rt = meta(run_dir)["rt"]
    assert rt["requested_priority"] == requested
    if requested is not None:
        # What was obtained, or why not, is recorded (root obtains it; others are told how).
        assert rt["sched_priority"] == requested or rt["sched_error"]
        refused = bool(rt["sched_error"]) or not rt["mlockall"]
        assert ("to grant it" in result.stdout) == refused
    else:
        assert rt["sched_policy"] == "SCHED_OTHER" and "real-time" not in result.stdout


def test_simulated_time_asks_for_real_time_only_when_told(tmp_path: Path) -> None:
    result, run_dir = run_cli(tmp_path, "--virtual-time")
    assert result.returncode == 0, result.stderr
    assert run_dir is not None and meta(run_dir)["rt"]["requested_priority"] is None


def test_no_rt_and_a_priority_contradict(tmp_path: Path) -> None:
    result, _ = run_cli(tmp_path, "--no-rt", "--rt-priority", "40")
    assert result.returncode == 2
    assert "--no-rt and --rt-priority contradict" in one_error_line(result)
    assert list(tmp_path.iterdir()) == []
