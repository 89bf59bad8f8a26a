"""Replaying a record's D/A volts into the plant, on records whose answer is known."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from prctl.cli.app import app, main
from prctl.config import load_rig
from prctl.plant import simulate_dac
from prctl.records.reader import RunRecord, load_run
from prctl.replay import recorded_start, replay
from tests.synthrun import MakeRun, write_samples_csv


def _as_simulated(record: RunRecord, shift: int = 0) -> RunRecord:
    """The record with its joints replaced by the plant's answer, `shift` ticks late, and
    its ticks on time (as in virtual time)."""
    rig = load_rig("prototype")
    samples = record.samples
    sim = simulate_dac(rig, recorded_start(record), samples["ao0_v"], samples["ao1_v"])
    n = samples["t_s"].size
    index = np.clip(np.arange(n) - shift, 0, n)
    columns = {**samples, **record.labels}
    columns["t_s"] = np.arange(n) * rig.control.period
    columns["lateness_s"] = np.zeros(n)
    columns["theta_rad"] = sim.theta[index]
    columns["xoa_m"] = sim.xoa[index]
    write_samples_csv(record.path / "samples.csv", columns)
    return load_run(record.path)


def test_a_record_of_the_plant_replays_exactly(make_run: MakeRun) -> None:
    record = _as_simulated(load_run(make_run()))
    result = replay(record, load_rig("prototype"))
    assert result.ticks_played == record.samples["t_s"].size
    for joint in (result.comparison.theta, result.comparison.xoa):
        assert joint.max_abs_difference < 1e-9 * abs(joint.planned_final)
    np.testing.assert_allclose(result.theta[:-1], record.samples["theta_rad"], rtol=1e-9)
    assert result.comparison.theta.simulated_final == result.theta[-1]


def test_a_record_one_tick_late_is_not_mistaken_for_the_plant(make_run: MakeRun) -> None:
    record = _as_simulated(load_run(make_run()), shift=1)
    theta = replay(record, load_rig("prototype")).comparison.theta
    # one tick of the rotation's peak speed (about 0.03 rad/s) is about 0.3 mrad
    assert theta.max_abs_difference > 1e-4


def test_a_failed_write_ends_the_replay(make_run: MakeRun) -> None:
    record = load_run(make_run(fail_at=120))
    result = replay(record, load_rig("prototype"))
    assert result.ticks_played == 120
    assert result.t.size == 121
    assert np.isfinite(result.comparison.theta.rms_difference)


def test_compare_writes_its_json_beside_the_record(make_run: MakeRun) -> None:
    run = make_run()
    result = CliRunner().invoke(app, ["compare", str(run), "--plant", "prototype-tables"])
    assert result.exit_code == 0, result.output
    out = run / "compare-prototype-tables"
    assert result.output.strip().splitlines()[-1] == str(out / "compare.json")
    doc = json.loads((out / "compare.json").read_text())
    assert doc["plant"] == "prototype + prototype-tables"
    assert doc["ticks_replayed"] == doc["ticks_recorded"] == load_run(run).samples["t_s"].size
    assert set(doc["joints"]["theta"]) == {
        "rms_difference_rad",
        "max_abs_difference_rad",
        "planned_final_rad",
        "measured_final_rad",
        "simulated_final_rad",
        "measured_final_error_pu",
        "simulated_final_error_pu",
        "measured_overshoot_pu",
        "simulated_overshoot_pu",
    }
    assert doc["error_pu"]["measured"] == json.loads((run / "meta.json").read_text())["error_pu"]
    assert (out / doc["figure"]).read_bytes()[:4] == b"\x89PNG"


def test_compare_of_a_bad_run_dir_exits_2_with_one_line(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "meta.json").write_text("[]")
    monkeypatch.setattr(sys, "argv", ["prctl", "compare", str(tmp_path)])
    with pytest.raises(SystemExit) as caught:
        main()
    assert caught.value.code == 2
    err = capsys.readouterr().err
    assert err == f"error: {tmp_path}: not a run directory: meta.json is not a JSON object\n"
