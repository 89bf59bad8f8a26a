"""`prctl compare` on real simulated records: noise level against the same plant, the
rotation's final error against the prototype's printed motors (docs/design.md §6)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from prctl.cli.app import app
from prctl.comparison import compare_joint
from prctl.config import RigConfig, with_plant
from prctl.errors import ConfigError
from prctl.records.reader import RunRecord, load_run, record_rig
from prctl.replay import replay
from tests.sim.runs import run_cli
from tests.unit.cli import one_error_line, prctl

#: whole moves and figures through the command line
pytestmark = pytest.mark.slow

NOISE_V = 0.005


def lsb(rig: RigConfig) -> tuple[float, float]:
    """One A/D step of each joint: the resolution a noise-free record has."""
    low, high = rig.daq.ai_range
    step = (high - low) / 2**rig.daq.ai_bits
    return step * abs(rig.theta.sensor_gain), step * abs(rig.xoa.sensor_gain)


def _record(tmp_path_factory: pytest.TempPathFactory, *board: str) -> RunRecord:
    result, run_dir = run_cli(tmp_path_factory.mktemp("runs"), "--virtual-time", *board)
    assert result.returncode == 0, result.stderr
    assert run_dir is not None
    return load_run(run_dir)


@pytest.fixture(scope="module")
def perfect(tmp_path_factory: pytest.TempPathFactory) -> RunRecord:
    """The thesis's move on the default simulated board: a perfect model, no noise."""
    return _record(tmp_path_factory)


@pytest.fixture(scope="module")
def noisy(tmp_path_factory: pytest.TempPathFactory) -> RunRecord:
    return _record(tmp_path_factory, "--board", f"sim://?seed=3&noise={NOISE_V}")


def test_against_the_same_plant_differences_are_the_a_d_resolution(perfect: RunRecord) -> None:
    rig = record_rig(perfect)
    result = replay(perfect, rig).comparison
    lsb_theta, lsb_xoa = lsb(rig)
    # quantisation alone: uniform error of one step has an RMS of step / sqrt(12)
    assert result.theta.rms_difference < lsb_theta / 2
    assert result.xoa.rms_difference < lsb_xoa / 2
    assert result.theta.max_abs_difference <= lsb_theta
    assert result.xoa.max_abs_difference <= lsb_xoa
    assert result.theta.simulated_final == pytest.approx(result.theta.measured_final, abs=lsb_theta)
    assert result.xoa.simulated_final == pytest.approx(result.xoa.measured_final, abs=lsb_xoa)


def test_against_the_same_plant_a_noisy_record_differs_by_its_noise(noisy: RunRecord) -> None:
    rig = record_rig(noisy)
    result = replay(noisy, rig).comparison
    lsb_theta, lsb_xoa = lsb(rig)
    for joint, gain, step in (
        (result.theta, rig.theta.sensor_gain, lsb_theta),
        (result.xoa, rig.xoa.sensor_gain, lsb_xoa),
    ):
        expected = np.hypot(NOISE_V * abs(gain), step / np.sqrt(12))
        assert 0.8 * expected < joint.rms_difference < 1.25 * expected


def test_the_printed_motors_carry_the_rotation_a_third_past(perfect: RunRecord) -> None:
    plant = with_plant(record_rig(perfect), "prototype-tables")
    result = replay(perfect, plant).comparison
    assert abs(result.theta.measured_final_error_pu or 1.0) < 0.03
    assert 0.25 < (result.theta.simulated_final_error_pu or 0.0) < 0.42
    # it runs past the goal and stays there: a final error, not an overshoot
    assert result.theta.simulated_overshoot_pu == 0.0
    # the translation's printed motor is the tuned one: no mismatch there
    assert abs(result.xoa.simulated_final_error_pu or 1.0) < 0.03
    lsb_theta, _ = lsb(plant)
    assert result.theta.rms_difference > 20 * lsb_theta


def test_compare_cli_writes_json_and_the_figure(perfect: RunRecord, tmp_path: Path) -> None:
    out = tmp_path / "cmp"
    result = CliRunner().invoke(
        app, ["compare", str(perfect.path), "--plant", "prototype-tables", "--out", str(out)]
    )
    assert result.exit_code == 0, result.output
    assert result.output.strip().splitlines()[-1] == str(out / "compare.json")
    assert "simulated final error (+ past, − short)" in result.output
    assert "+33." in result.output
    assert "simulated overshoot (past goal and back)" in result.output
    doc = json.loads((out / "compare.json").read_text())
    assert doc["plant"] == "prototype + prototype-tables"
    assert doc["ticks_recorded"] == doc["ticks_replayed"] == perfect.samples["t_s"].size
    theta = doc["joints"]["theta"]
    assert theta["simulated_final_error_pu"] > 0.25
    assert theta["simulated_overshoot_pu"] == 0.0
    assert theta["rms_difference_rad"] > 0.0
    assert set(doc["joints"]["xoa"]) >= {"rms_difference_m", "simulated_final_m"}
    assert doc["error_pu"]["measured"] == perfect.meta["error_pu"]
    assert (out / doc["figure"]).read_bytes()[:4] == b"\x89PNG"


def test_compare_defaults_beside_the_record(perfect: RunRecord) -> None:
    result = CliRunner().invoke(app, ["compare", str(perfect.path)])
    assert result.exit_code == 0, result.output
    assert (perfect.path / "compare" / "compare.json").is_file()
    assert (perfect.path / "compare" / "compare.png").is_file()


def test_the_compare_figure_plots_the_replay(perfect: RunRecord) -> None:
    from prctl.cli.compare_view import joint_note
    from prctl.figures.joints import Simulated, joints_figure

    plant = with_plant(record_rig(perfect), "prototype-tables")
    replayed = replay(perfect, plant)
    simulated = Simulated("tables", replayed.t, replayed.joints)
    notes = {"theta_rad": joint_note(replayed.comparison.theta)}
    theta_ax, _, xoa_ax, _ = joints_figure(perfect, simulated, notes).axes
    title = theta_ax.get_title().splitlines()
    assert title[1].startswith("final error: measured +")
    assert "simulated +33." in title[1]
    assert title[2] == "overshoot: measured none, simulated none"
    assert xoa_ax.get_title() == "translation xoa"
    (line,) = [ln for ln in theta_ax.get_lines() if str(ln.get_label()).startswith("simulated")]
    np.testing.assert_array_equal(np.asarray(line.get_ydata()), replayed.theta)
    # the record's D/A volts were played: the sim is as long as the record, plus its end
    assert replayed.t.size == perfect.samples["t_s"].size + 1


def test_an_aborted_run_replays_up_to_its_last_write(tmp_path: Path) -> None:
    frozen_at = 1.0
    board = f"sim://?fault=stuck-pot&at={frozen_at}"
    result, run_dir = run_cli(tmp_path, "--virtual-time", "--board", board)
    assert result.returncode == 1
    assert run_dir is not None
    record = load_run(run_dir)
    rig = record_rig(record)
    replayed = replay(record, rig)
    # the safety check stopped the last tick before its write: NaN volts in the record
    written = int(np.isfinite(record.samples["ao0_v"]).sum())
    assert replayed.ticks_played == written == record.samples["t_s"].size - 1
    assert replayed.t.size == written + 1
    assert np.isfinite(replayed.comparison.theta.rms_difference)
    # until the pots froze, the record and the replay agree to the A/D's resolution
    t = record.samples["t_s"]
    before = t < frozen_at - 0.02
    theta = compare_joint(
        t[before],
        record.samples["theta_rad"][before],
        replayed.t,
        replayed.theta,
        planned=record.table["theta_rad"],
        measured_final=0.0,
    )
    assert theta.max_abs_difference <= lsb(rig)[0]


def test_compare_refuses_a_directory_that_is_not_a_run(tmp_path: Path) -> None:
    (tmp_path / "meta.json").write_text("{}")
    result = prctl("compare", tmp_path)
    assert result.returncode == 2
    assert "meta.json lacks status" in one_error_line(result)


def test_compare_refuses_an_unknown_plant(perfect: RunRecord) -> None:
    result = CliRunner().invoke(app, ["compare", str(perfect.path), "--plant", "no-such-plant"])
    assert isinstance(result.exception, ConfigError)
    assert result.exception.exit_code == 2
    assert "no such plant overlay 'no-such-plant'" in str(result.exception)
