"""`prctl identify` on the simulated board (noise 2 mV, fixed seeds, virtual time): the
written rig recovers each plant overlay's motors, predicts a new move and plans tables
that land; an interrupted experiment ends like a move and writes nothing."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from prctl.config import RigConfig, load_rig, with_plant
from prctl.config_files import shipped_dir
from prctl.identify.acceptance import effective_truth
from prctl.identify.rigfile import Replacement, replace_keys
from prctl.plan.moveplan import home_pose, plan_table
from prctl.plant.playback import simulate_dac
from prctl.runner.outcome import picture_error
from prctl.runner.sensors import ai_lsb
from prctl.tune.landing import LANDED_COUNTS, TARGETS, land
from prctl.tune.landing import PLANTS as LANDING_PLANTS
from tests.sim.faults import FAULT_ENDS, FaultEnd
from tests.sim.runs import meta, run_cli
from tests.unit.cli import one_error_line, prctl

#: identification experiments, whole
pytestmark = pytest.mark.slow

NOISE = "noise=0.002"
INCH = 0.0254
#: what a lab knows from the nameplate (SI units); the experiment measures the rest
NAMEPLATE = {"R": "ohm", "L": "H", "Kt": "N*m/A", "Kb": "V*s/rad", "gear_ratio": ""}
#: Prototype A (Table C.5) has no rig file: the prototype's with Prototype A's nameplate
#: and guesses for the rest 15-25 % off, as a lab's first file might be
GUESS = {"J": 1.2, "Tc": 1.15, "Ts": 0.8}
SI = {"J": "kg*m**2", "Tc": "N*m", "Ts": "N*m"}


def prototype_a_guess(directory: Path) -> Path:
    truth = with_plant(load_rig("prototype"), "prototype-a")
    replacements = {}
    for axis in ("theta", "xoa"):
        motor = getattr(truth, axis).motor
        for key, unit in NAMEPLATE.items():
            replacements[f"{axis}.motor.{key}"] = Replacement(getattr(motor, key), unit)
        for key, factor in GUESS.items():
            replacements[f"{axis}.motor.{key}"] = Replacement(getattr(motor, key) * factor, SI[key])
    assert truth.xoa.motor.radius is not None
    replacements["xoa.motor.radius"] = Replacement(truth.xoa.motor.radius, "m")
    path = directory / "prototype-a-guess.toml"
    path.write_text(replace_keys((shipped_dir() / "prototype.toml").read_text(), replacements))
    return path


@dataclass(frozen=True)
class Identified:
    rig: str  # what --rig was given
    plant: str  # the simulated board's overlay
    truth: RigConfig  # the simulated plant's values
    written: Path
    run_dir: Path
    stdout: str


def identify(
    tmp: Path, rig: str, plant: str, *board_options: str
) -> subprocess.CompletedProcess[str]:
    board = "&".join((f"sim://?plant={plant}", *board_options))
    return prctl(
        "identify",
        "--rig",
        rig,
        "--board",
        board,
        "--virtual-time",
        "--yes",
        "--write",
        tmp / "identified.toml",
        "--runs-dir",
        tmp / "runs",
        timeout=300,
    )


PLANTS = {"prototype-tables": "prototype", "model-tables": "model", "prototype-a": None}


@pytest.fixture(scope="module", params=list(PLANTS))
def identified(
    request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory
) -> Identified:
    plant: str = request.param
    tmp = tmp_path_factory.mktemp(plant)
    rig = PLANTS[plant] or str(prototype_a_guess(tmp))
    result = identify(tmp, rig, plant, NOISE, "seed=11")
    assert result.returncode == 0, result.stderr
    (run_dir,) = (tmp / "runs").iterdir()
    return Identified(
        rig=rig,
        plant=plant,
        truth=with_plant(load_rig(rig), plant),
        written=tmp / "identified.toml",
        run_dir=run_dir,
        stdout=result.stdout,
    )


def test_the_written_rig_recovers_the_plants_motors(identified: Identified) -> None:
    found, given = load_rig(str(identified.written)), load_rig(identified.rig)
    # the values that make the rig's model, with its own R, Kt, Kb and D, be the plant's
    truth = effective_truth(given, identified.plant)
    for axis in ("theta", "xoa"):
        true, got = truth[axis], getattr(found, axis).motor
        own = getattr(given, axis).motor
        assert got.Tc == pytest.approx(true["Tc"], rel=0.03), axis
        assert got.Ts == pytest.approx(true["Ts"], rel=0.03), axis
        assert got.J == pytest.approx(true["J"], rel=0.10), axis
        assert got.gear_ratio == pytest.approx(true["gear_ratio"], rel=0.03), axis
        # what the experiment does not fit stays the rig's
        assert (got.Kb, got.R, got.Kt, got.D) == (own.Kb, own.R, own.Kt, own.D)


def test_the_rig_file_is_the_rigs_own_with_a_header(identified: Identified) -> None:
    text = identified.written.read_text()
    assert text.startswith("# identified.toml: ")
    assert str(identified.run_dir) in text.split("\n\n", 1)[0]
    assert text.count("# identified, ± ") == 10
    checked = prctl("check-config", identified.written)
    assert checked.returncode == 0, checked.stderr


def test_the_experiment_is_an_ordinary_record(identified: Identified) -> None:
    m = meta(identified.run_dir)
    assert m["kind"] == "identify" and m["status"] == "completed"
    assert m["outputs_zeroed"] is True
    assert [s["axis"] for s in m["identify"]["segments"]] == ["theta", "xoa"]
    for axis in ("theta", "xoa"):
        assert (identified.run_dir / "figures" / f"identify-{axis}.png").stat().st_size > 10_000
    fits = json.loads((identified.run_dir / "identify.json").read_text())
    assert fits["theta"]["rms_counts"] < 1.2 and fits["xoa"]["rms_counts"] < 1.2
    assert "R, Kt, Kb, D, L held" in identified.stdout and "theta.motor.Ts" in identified.stdout
    plotted = prctl("plot", identified.run_dir, "--out", identified.run_dir / "plot")
    assert plotted.returncode == 0, plotted.stderr


def _compare_rms(run_dir: Path, *args: str | Path) -> tuple[float, float]:
    result = prctl("compare", run_dir, *args)
    assert result.returncode == 0, result.stderr
    doc = json.loads(Path(result.stdout.strip().splitlines()[-1]).read_text())
    joints = doc["joints"]
    return joints["theta"]["rms_difference_rad"], joints["xoa"]["rms_difference_m"]


def test_compare_of_a_new_move_against_the_identified_rig(
    identified: Identified, tmp_path: Path
) -> None:
    board = f"sim://?plant={identified.plant}&{NOISE}&seed=5"
    result, run_dir = run_cli(tmp_path, "--virtual-time", "--board", board, rig=identified.rig)
    assert result.returncode == 0, result.stderr
    assert run_dir is not None
    rig = load_rig(identified.rig)
    lsb = ai_lsb(rig)
    counts = (lsb * abs(rig.theta.sensor_gain), lsb * abs(rig.xoa.sensor_gain))
    shipped = np.array(_compare_rms(run_dir)) / counts
    found = np.array(_compare_rms(run_dir, "--rig", identified.written)) / counts
    assert np.all(found < 2.0), found
    if identified.plant != "model-tables":  # its printed motors are the rig's, to 0.4 %
        assert shipped.max() > 5 * max(found.max(), 1.0), (shipped, found)


#: picture points (in) to plan tables to from home, within the prototype's travel
SET_POINTS = ((0.1378, 0.1378), (0.2, -0.1), (0.3, 0.3), (-0.2, 0.25), (0.3, -0.2))
#: per plant, the set points whose table from the true values lands within 2 %: the
#: others stick at break-away (docs/design.md §5), Prototype A's everywhere (its 4-tick pulse
#: leaves the shafts below break-away at this gearing)
LANDING = {
    "prototype-tables": [(0.3, 0.3), (-0.2, 0.25), (0.3, -0.2)],
    "model-tables": [(0.3, 0.3), (-0.2, 0.25), (0.3, -0.2)],
    "prototype-a": [],
}


def _landing(plant: RigConfig, planner: RigConfig, x: float, y: float) -> float:
    """The largest per-unit picture error when `planner`'s table plays on `plant`."""
    start = home_pose(plant)
    table = plan_table(planner, start, x, y)
    settle = round(plant.control.settle_time / plant.control.period)
    run = simulate_dac(plant, start, table.theta.dac, table.xoa.dac, settle_ticks=settle)
    error = picture_error(plant, x, y, run.final)
    return max(abs(error.x or 0.0), abs(error.y or 0.0))


def test_tables_from_the_identified_values_land_where_the_true_ones_do(
    identified: Identified,
) -> None:
    found = load_rig(str(identified.written))
    landed = []
    for x_in, y_in in SET_POINTS:
        x, y = x_in * INCH, y_in * INCH
        if _landing(identified.truth, identified.truth, x, y) <= 0.02:
            landed.append((x_in, y_in))
            assert _landing(identified.truth, found, x, y) <= 0.02, (x_in, y_in)
    assert landed == LANDING[identified.plant]


def test_from_an_ordinary_move_only_tc_is_fitted(tmp_path: Path) -> None:
    board = f"sim://?plant=prototype-tables&{NOISE}&seed=7"
    moved, run_dir = run_cli(tmp_path / "runs", "--virtual-time", "--board", board)
    assert moved.returncode == 0, moved.stderr
    assert run_dir is not None
    out = tmp_path / "from-move.toml"
    result = prctl("identify", "--rig", "prototype", "--from", run_dir, "--write", out)
    assert result.returncode == 0, result.stderr
    assert "fitting Tc of theta, xoa" in result.stdout
    assert "Ts held: a move's break-away pulse only bounds it from above" in result.stdout
    fits = json.loads((run_dir / "identify.json").read_text())
    assert set(fits["theta"]["values"]) == {"Tc"}
    shipped, found = load_rig("prototype"), load_rig(str(out))
    assert found.theta.motor.Ts == shipped.theta.motor.Ts
    assert found.theta.motor.J == shipped.theta.motor.J
    # the move's overshoot says Tc is lower than the shipped value, as Table C.4 prints
    assert found.theta.motor.Tc < shipped.theta.motor.Tc


def _no_file_and_zeroed(tmp: Path) -> dict[str, Any]:
    assert not (tmp / "identified.toml").exists()
    (run_dir,) = (tmp / "runs").iterdir()
    m = meta(run_dir)
    assert m["kind"] == "identify" and m["outputs_zeroed"] is True
    return m


@pytest.mark.parametrize(
    "end", [end for end in FAULT_ENDS if end.zeroed], ids=lambda end: end.fault
)
def test_a_fault_ends_the_experiment_like_a_move(tmp_path: Path, end: FaultEnd) -> None:
    result = identify(tmp_path, "prototype", "prototype-tables", f"fault={end.fault}", "at=3")
    assert result.returncode == 1, result.stderr
    assert "nothing fitted, no rig file written" in result.stderr
    m = _no_file_and_zeroed(tmp_path)
    assert m["status"] == end.status and m["reason"].startswith(end.reason), m["reason"]


@pytest.mark.parametrize(("signum", "code"), [(signal.SIGINT, 130), (signal.SIGTERM, 1)])
def test_a_signal_ends_the_experiment_like_a_move(
    tmp_path: Path, patient_rig: str, signum: signal.Signals, code: int
) -> None:
    # in real time, on the patient rig: in virtual time the experiment's 40 s play in
    # a third of a wall second, which a loaded machine can let pass before the signal
    process = subprocess.Popen(
        [
            *(sys.executable, "-m", "prctl", "identify", "--rig", patient_rig, "--yes"),
            *("--rt-priority", "10"),
            "--write",
            str(tmp_path / "identified.toml"),
            "--runs-dir",
            str(tmp_path / "runs"),
        ],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 60
    while not list((tmp_path / "runs").glob("*/meta.json")):
        assert time.monotonic() < deadline and process.poll() is None, process.communicate()
        time.sleep(0.01)
    process.send_signal(signum)
    _, err = process.communicate(timeout=60)
    assert process.returncode == code, err
    m = _no_file_and_zeroed(tmp_path)
    assert m["status"] == "aborted" and m["reason"] == f"{signum.name} received"


@pytest.mark.parametrize(
    ("args", "names"),
    [
        (("--axis", "z", "--write", "{out}"), "--axis"),
        (("--write", "out.txt"), "--write"),
        (("--board", "serial:///dev/null", "--virtual-time", "--write", "{out}"), "--virtual"),
        (("--from", "no-such-run", "--write", "{out}"), "no such run directory"),
        (("--rt-priority", "0", "--write", "{out}"), "--rt-priority: 0 is not a valid priority"),
        (("--no-rt", "--rt-priority", "40", "--write", "{out}"), "--no-rt and --rt-priority"),
    ],
)
def test_bad_input_is_one_line_and_moves_nothing(
    tmp_path: Path, args: tuple[str, ...], names: str
) -> None:
    out = tmp_path / "out.toml"
    given = [arg.format(out=out) for arg in args]
    result = prctl("identify", "--rig", "prototype", "--yes", *given, "--runs-dir", tmp_path)
    assert result.returncode == 2
    assert names in one_error_line(result)
    assert not list(tmp_path.glob("*/meta.json")) and not out.exists()


#: identify's real-time options, and the priority each has the experiment ask for
REAL_TIME = {
    "default": ((), 40),
    "given": (("--rt-priority", "12"), 12),
    "none": (("--no-rt",), None),
}


@pytest.mark.parametrize("asked", list(REAL_TIME))
def test_the_experiment_asks_for_real_time_as_a_move_does(tmp_path: Path, asked: str) -> None:
    args, requested = REAL_TIME[asked]
    # In real time, ended by a fault 3 s in: the record's `rt` is written by then.
    out = tmp_path / "identified.toml"
    result = prctl(
        "identify", "--rig", "prototype", "--board", "sim://?fault=ai-error&at=3", "--yes",
        "--write", out, "--runs-dir", tmp_path / "runs", *args,
    )  # fmt: skip
    assert result.returncode == 1, result.stderr
    rt = _no_file_and_zeroed(tmp_path)["rt"]
    assert rt["requested_priority"] == requested
    fifo = requested is not None and rt["sched_error"] is None  # as root it is granted
    obtained = ("SCHED_FIFO", requested) if fifo else ("SCHED_OTHER", 0)
    assert (rt["sched_policy"], rt["sched_priority"]) == obtained
    # the summary's line says what was obtained, and after a refusal how to grant it
    said = [line for line in result.stdout.splitlines() if line.startswith("real-time: ")]
    assert len(said) == (requested is not None)
    refused = requested is not None and not (fifo and rt["mlockall"])
    assert ("to grant it" in result.stdout) == refused


def test_the_experiment_in_simulated_time_asks_for_real_time_only_when_told(
    tmp_path: Path,
) -> None:
    result = identify(tmp_path, "prototype", "prototype-tables", "fault=ai-error", "at=3")
    assert result.returncode == 1, result.stderr
    assert _no_file_and_zeroed(tmp_path)["rt"]["requested_priority"] is None


def test_pid_with_the_identified_rig_lands_every_set_point_within_two_counts(
    identified: Identified,
) -> None:
    # issue 17 on top of issue 15: the written rig carries gains tuned for the motors
    # identify measured, and they land where the shipped ones stick-slip (prototype-a)
    rig = load_rig(str(identified.written))
    assert "from the identified model" in identified.written.read_text()
    url = f"sim://?plant={identified.plant}&noise=0.001&seed=1"
    targets = TARGETS[LANDING_PLANTS[identified.plant]]
    assert len(targets) >= 8
    moves = {target: land(rig, url, target) for target in targets}
    assert not {t: m for t, m in moves.items() if m.stuck}
    assert all(m.worst_counts <= LANDED_COUNTS for m in moves.values()), moves


def test_an_experiment_on_a_plant_that_barely_turns_is_fitted_by_watching_it(
    tmp_path: Path,
) -> None:
    # Damping 2 600 times the prototype's: the excitation that watches the joint raises
    # its levels until the joint moves, and the fit's effective values describe it
    # (issue 27), where the planned excitation of old left nothing the fit could use.
    jammed = tmp_path / "jammed.toml"
    jammed.write_text(
        'description = "jammed"\n'
        '[theta.motor]\nD = "0.5 ozf*in/(rad/s)"\n'
        '[xoa.motor]\nD = "0.5 ozf*in/(rad/s)"\n'
    )
    result = identify(tmp_path, "prototype", str(jammed), NOISE, "seed=11")
    assert result.returncode == 0, result.stderr
    (run_dir,) = (tmp_path / "runs").iterdir()
    assert meta(run_dir)["status"] == "completed"
    assert (run_dir / "identify.json").is_file()
    written = load_rig(str(tmp_path / "identified.toml"))
    shipped = load_rig("prototype")
    # the damping a 2 600-fold D adds is seen through the effective gear ratio
    assert written.theta.motor.gear_ratio > shipped.theta.motor.gear_ratio
