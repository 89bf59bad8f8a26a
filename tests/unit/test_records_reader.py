"""Reading a run directory back: columns by name, and one-line refusals of non-runs."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from prctl.config import load_rig
from prctl.errors import ConfigError
from prctl.plan.moveplan import plan_table
from prctl.records.reader import load_run, record_rig
from tests.synthrun import START, TARGET_M, MakeRun


def test_reads_table_samples_and_meta(make_run: MakeRun) -> None:
    record = load_run(make_run(start=START, target=TARGET_M))
    planned = plan_table(load_rig("prototype"), START, *TARGET_M)
    np.testing.assert_allclose(record.table["theta_rad"], planned.trajectory.theta, rtol=1e-9)
    np.testing.assert_allclose(record.table["ao1_v"], planned.xoa.dac, rtol=1e-9)
    period = load_rig("prototype").control.period
    n = record.samples["t_s"].size
    started = np.arange(n) * period + record.samples["lateness_s"]
    np.testing.assert_allclose(record.samples["t_s"], started, atol=1e-12)
    assert record.samples["ao0_v"][: planned.trajectory.ticks] == pytest.approx(planned.theta.dac)
    assert record.meta["target"]["x_m"] == TARGET_M[0]


def test_text_columns_are_kept_apart(make_run: MakeRun) -> None:
    record = load_run(make_run())
    assert "phase" not in record.samples
    assert set(record.labels["phase"]) == {"move", "settle"}
    assert record.labels["phase"].size == record.samples["t_s"].size


def _refusal(run_dir: Path) -> str:
    with pytest.raises(ConfigError) as caught:
        load_run(run_dir)
    message = str(caught.value)
    assert "\n" not in message
    assert caught.value.exit_code == 2
    return message


def test_refuses_a_missing_directory(tmp_path: Path) -> None:
    assert "no such run directory" in _refusal(tmp_path / "nowhere")


@pytest.mark.parametrize("name", ["meta.json", "samples.csv", "table.csv"])
def test_names_the_missing_file(make_run: MakeRun, name: str) -> None:
    run = make_run()
    (run / name).unlink()
    assert f"no {name}" in _refusal(run)


def _rewrite_meta(run: Path, change: Callable[[dict[str, Any]], None]) -> None:
    meta = json.loads((run / "meta.json").read_text())
    change(meta)
    (run / "meta.json").write_text(json.dumps(meta))


def test_names_the_missing_meta_keys(make_run: MakeRun) -> None:
    run = make_run()

    def drop(meta: dict[str, Any]) -> None:
        del meta["target"]["y_m"], meta["status"]

    _rewrite_meta(run, drop)
    message = _refusal(run)
    assert "meta.json lacks" in message
    assert "status" in message
    assert "target.y_m" in message


def test_refuses_meta_that_is_not_json(make_run: MakeRun) -> None:
    run = make_run()
    (run / "meta.json").write_text("{not json")
    assert "meta.json is not readable JSON" in _refusal(run)


def _rewrite_samples(run: Path, change: Callable[[list[str]], list[str]]) -> None:
    lines = (run / "samples.csv").read_text().splitlines()
    (run / "samples.csv").write_text("\n".join(change(lines)) + "\n")


def test_names_the_missing_sample_column(make_run: MakeRun) -> None:
    run = make_run()
    _rewrite_samples(run, lambda lines: [lines[0].replace("ai2_v", "ai9_v"), *lines[1:]])
    assert "samples.csv lacks columns ai2_v" in _refusal(run)


def test_refuses_a_ragged_samples_row(make_run: MakeRun) -> None:
    run = make_run()
    _rewrite_samples(run, lambda lines: [*lines[:3], lines[3] + ",1.0", *lines[4:]])
    assert "samples.csv line 4" in _refusal(run)


def test_refuses_text_in_a_numeric_column(make_run: MakeRun) -> None:
    run = make_run()
    _rewrite_samples(run, lambda lines: [lines[0], "oops" + lines[1][lines[1].index(",") :]])
    assert "samples.csv column t_s is not numeric" in _refusal(run)


def test_refuses_an_unreadable_table(make_run: MakeRun) -> None:
    run = make_run()
    (run / "table.csv").write_text("k,t_s\n0,zero\n")
    assert "table.csv is not readable" in _refusal(run)


def test_rig_comes_from_the_config_snapshot(make_run: MakeRun) -> None:
    record = load_run(make_run())
    record.meta["config"]["geometry"]["x_camera"] = "6 in"
    assert record_rig(record).geometry.x_camera == pytest.approx(6 * 0.0254)


def test_rig_falls_back_to_its_name(make_run: MakeRun) -> None:
    record = load_run(make_run(with_config=False))
    assert record_rig(record).geometry == load_rig("prototype").geometry


def test_a_bad_snapshot_is_a_config_error(make_run: MakeRun) -> None:
    record = load_run(make_run())
    record.meta["config"]["geometry"]["l1"] = "-1 in"
    with pytest.raises(ConfigError, match=r"meta\.json: config: geometry\.l1"):
        record_rig(record)


def test_refuses_an_unknown_status(make_run: MakeRun) -> None:
    run = make_run()

    def rename(meta: dict[str, Any]) -> None:
        meta["status"] = "done"

    _rewrite_meta(run, rename)
    assert "status 'done' is not one of running, completed, aborted, failed" in _refusal(run)
