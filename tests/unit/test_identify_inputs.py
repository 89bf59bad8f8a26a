"""`identify --from` given records that say nothing: refused in one line, nothing written.

Forged segments, another rig's record, pots that read NaN or never moved, and a fit
whose values the data do not determine are each exit 2 with the record named, and leave
neither the rig file nor the record's identify.json.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from prctl.identify.fit import AxisFit, Window
from prctl.identify.usable import NotIdentifiedError, check_fits
from prctl.plan.planner import Pose
from tests.synthrun import MakeRun
from tests.unit.cli import one_error_line, prctl


def _identify_from(run: Path, out: Path, rig: str = "prototype") -> str:
    result = prctl("identify", "--rig", rig, "--from", run, "--write", out, timeout=300)
    assert result.returncode == 2, result.stderr
    assert not out.exists() and not (run / "identify.json").exists()
    return one_error_line(result)


@pytest.mark.parametrize(
    ("identify", "said"),
    [
        ({"segments": "theta"}, "meta.json's identify.segments is not a list of segments"),
        ({"segments": [{}]}, "identify.segments[0].axis is None; expected theta or xoa"),
        ({"segments": ["x"]}, "identify.segments[0] is 'x', not an object"),
        (
            {"segments": [{"axis": "theta", "start": "0", "stop": 500}]},
            "identify.segments[0] start '0' and stop 500 are not ticks",
        ),
        ("forged", "meta.json's identify.segments is not a list of segments"),
    ],
)
def test_forged_segments_are_refused_in_one_line(
    make_run: MakeRun, tmp_path: Path, identify: Any, said: str
) -> None:
    run = make_run(meta_changes={"kind": "identify", "identify": identify})
    line = _identify_from(run, tmp_path / "out.toml")
    assert line.startswith(f"error: {run}: cannot fit this record: ")
    assert said in line


def test_another_rigs_record_is_refused_naming_both_rigs(make_run: MakeRun, tmp_path: Path) -> None:
    run = make_run(meta_changes={"rig": "model"})
    line = _identify_from(run, tmp_path / "out.toml")
    assert line == (
        f"error: {run}: cannot fit this record: it was recorded on the rig 'model', not "
        "'prototype'; fit it with --rig model, or give a record of prototype"
    )


def _set_pots(run: Path, value: str | None) -> None:
    """Every pot reading NaN (`None`: the first reading kept throughout)."""
    path = run / "samples.csv"
    with path.open(newline="") as fh:
        rows = list(csv.reader(fh))
    columns = [rows[0].index(name) for name in ("ai1_v", "ai3_v")]
    for row in rows[1:]:
        for i in columns:
            row[i] = value if value is not None else rows[1][i]
    with path.open("w", newline="") as fh:
        csv.writer(fh, lineterminator="\n").writerows(rows)


@pytest.mark.parametrize(
    ("value", "said"),
    [
        ("nan", "cannot fit theta: its pot has no reading in the played ticks (every one NaN)"),
        (None, "cannot fit theta: its pot never moved (its readings spread over 0.0 A/D counts"),
    ],
)
def test_pots_that_say_nothing_are_not_fitted(
    make_run: MakeRun, tmp_path: Path, value: str | None, said: str
) -> None:
    run = make_run()
    _set_pots(run, value)
    line = _identify_from(run, tmp_path / "out.toml")
    assert line.startswith(f"error: {run}: {said}")
    assert line.endswith("nothing written")


def _fit(values: dict[str, float], errors: dict[str, float]) -> AxisFit:
    window = Window(
        axis="theta",
        start=Pose(theta=0.0, xoa=0.085),
        dac_theta=np.zeros(60),
        dac_xoa=np.zeros(60),
        pot=np.zeros(60),
        source="runs/r1",
    )
    config = {key: 1.0 for key in values}
    return AxisFit("theta", config, values, errors, {}, 1.0, 1.0, 3, (window,))


@pytest.mark.parametrize(
    ("value", "error", "said"),
    [
        (0.0013, math.inf, "its standard error is inf"),
        (0.0013, math.nan, "its standard error is nan"),
        (math.nan, 1e-6, "its value is nan"),
        (0.0013, 0.002, "its standard error 0.002 is as large as the value 0.0013"),
        (0.0, 0.0, "its standard error 0 is as large as the value 0"),
    ],
)
def test_a_value_the_data_do_not_determine_is_not_identified(
    value: float, error: float, said: str
) -> None:
    with pytest.raises(NotIdentifiedError) as refused:
        check_fits([_fit({"J": 5.9e-7, "Tc": value}, {"J": 1.7e-9, "Tc": error})])
    assert str(refused.value) == (
        f"runs/r1: theta.motor.Tc is not identified ({said}): the records do not determine "
        "it; nothing written"
    )


def test_a_determined_fit_passes() -> None:
    check_fits([_fit({"J": 5.9e-7, "Tc": 9.9e-4}, {"J": 1.7e-9, "Tc": 2.9e-7})])  # no raise
