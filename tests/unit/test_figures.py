"""The figures' content, read back from matplotlib's objects, and the index page."""

from __future__ import annotations

import base64
import re
from pathlib import Path

import numpy as np
import pytest
from matplotlib.axes import Axes
from matplotlib.lines import Line2D
from matplotlib.patches import Rectangle
from matplotlib.text import Annotation
from numpy.typing import ArrayLike

from prctl.config import load_rig
from prctl.figures.index import write_index
from prctl.figures.joints import joints_figure
from prctl.figures.loopback import loopback_figure
from prctl.figures.path import path_figure
from prctl.figures.render import render_run, run_figures
from prctl.figures.summary import summary_rows
from prctl.figures.timing import timing_figure
from prctl.records.reader import FloatArray, RunRecord, load_run
from tests.synthrun import OVERRUN_TICKS, MakeRun


@pytest.fixture
def record(make_run: MakeRun) -> RunRecord:
    return load_run(make_run())


def _line(ax: Axes, label_start: str) -> Line2D:
    matches = [line for line in ax.get_lines() if str(line.get_label()).startswith(label_start)]
    assert len(matches) == 1, [line.get_label() for line in ax.get_lines()]
    return matches[0]


def _xy(line: Line2D) -> tuple[FloatArray, FloatArray]:
    return (
        np.asarray(line.get_xdata(), dtype=np.float64),
        np.asarray(line.get_ydata(), dtype=np.float64),
    )


def _assert_line(line: Line2D, x: ArrayLike, y: ArrayLike) -> None:
    line_x, line_y = _xy(line)
    np.testing.assert_array_equal(line_x, x)
    np.testing.assert_array_equal(line_y, y)


def _legend_texts(ax: Axes) -> list[str]:
    legend = ax.get_legend()
    assert legend is not None
    return [text.get_text() for text in legend.get_texts()]


def test_joints_planned_and_measured(record: RunRecord) -> None:
    fig = joints_figure(record)
    assert fig.get_suptitle() == "Joints: planned vs measured"
    theta_ax, _, xoa_ax, _ = fig.axes
    for ax, column, unit in ((theta_ax, "theta_rad", "(rad)"), (xoa_ax, "xoa_m", "(m)")):
        _assert_line(_line(ax, "planned"), record.table["t_s"], record.table[column])
        _assert_line(_line(ax, "measured"), record.samples["t_s"], record.samples[column])
        assert unit in ax.get_ylabel()
        assert "(s)" in ax.get_xlabel()
        assert ax.get_title()
        assert len(_legend_texts(ax)) == 3


def test_joints_tracking_error_has_its_own_axis(record: RunRecord) -> None:
    _, theta_error, _, xoa_error = joints_figure(record).axes
    t = record.samples["t_s"]
    for ax, column in ((theta_error, "theta_rad"), (xoa_error, "xoa_m")):
        planned = np.interp(t, record.table["t_s"], record.table[column])
        line_t, error = _xy(_line(ax, "measured − planned"))
        np.testing.assert_array_equal(line_t, t)
        np.testing.assert_allclose(error, record.samples[column] - planned)
        assert "tracking error" in ax.get_title()
        # after the table the plan holds its last value, as the loop's set point does
        assert error[-1] == pytest.approx(record.samples[column][-1] - record.table[column][-1])


def test_joints_mark_where_the_settle_begins(record: RunRecord) -> None:
    first_settle = int(np.flatnonzero(record.labels["phase"] == "settle")[0])
    at = record.samples["t_s"][first_settle]
    for ax in joints_figure(record).axes:
        boundary = _line(ax, "move ends, settle begins")
        np.testing.assert_allclose(_xy(boundary)[0], [at, at])


def test_joints_title_says_why_a_run_was_aborted(make_run: MakeRun) -> None:
    reason = "θ left its travel at tick 120"
    record = load_run(make_run(fail_at=120, meta_changes={"status": "aborted", "reason": reason}))
    fig = joints_figure(record)
    assert fig.get_suptitle().splitlines()[1] == f"ABORTED: {reason}"
    long_reason = "potentiometer readings unchanged for 25 ticks at t=1.04 s " * 3
    record.meta["reason"] = long_reason
    lines = joints_figure(record).get_suptitle().splitlines()
    assert " ".join(lines[1:]) == f"ABORTED: {long_reason.strip()}"
    assert max(len(line) for line in lines) <= 80
    # stopped during the move: no settle to mark
    assert not any("settle" in str(line.get_label()) for line in fig.axes[0].get_lines())


def test_loopback_pairs_each_dac_with_its_channel(record: RunRecord) -> None:
    fig = loopback_figure(record)
    t = record.samples["t_s"]
    pairs = (("ao0_v", "ai0_v", "θ"), ("ao1_v", "ai2_v", "xoa"))
    for ax, (ao, ai, joint) in zip(fig.axes, pairs, strict=True):
        _assert_line(_line(ax, f"D/A command {joint}"), t, record.samples[ao])
        _assert_line(_line(ax, f"{joint} command read back"), t, record.samples[ai])
        assert not any("_v" in text for text in _legend_texts(ax))
        assert "(V)" in ax.get_ylabel()
        assert "(s)" in ax.get_xlabel()
        assert len(_legend_texts(ax)) == 2


def test_paths_of_tip_and_picture_point(record: RunRecord) -> None:
    geometry = load_rig("prototype").geometry
    (ax,) = path_figure(record, geometry).axes
    x, y = record.meta["target"]["x_m"], record.meta["target"]["y_m"]
    for joints, which in ((record.samples, "measured"), (record.table, "planned")):
        tip_x = joints["xoa_m"] + geometry.l1 * np.cos(joints["theta_rad"])
        tip_y = geometry.l1 * np.sin(joints["theta_rad"])
        line_x, line_y = _xy(_line(ax, f"tip, {which}"))
        np.testing.assert_allclose(line_x, tip_x, rtol=1e-12)
        np.testing.assert_allclose(line_y, tip_y, rtol=1e-12)
        line_x, line_y = _xy(_line(ax, f"picture point, {which}"))
        np.testing.assert_allclose(line_x, tip_x + x, rtol=1e-12)
        np.testing.assert_allclose(line_y, tip_y + y, rtol=1e-12)
    _assert_line(_line(ax, "target: camera"), [geometry.x_camera], [0.0])
    assert "(m)" in ax.get_xlabel()
    assert "(m)" in ax.get_ylabel()
    assert len(_legend_texts(ax)) == 8


def test_paths_mark_start_end_and_the_direction(record: RunRecord) -> None:
    geometry = load_rig("prototype").geometry
    (ax,) = path_figure(record, geometry).axes
    picture_x, picture_y = _xy(_line(ax, "picture point, measured"))
    _assert_line(_line(ax, "start"), picture_x[:1], picture_y[:1])
    _assert_line(_line(ax, "end"), picture_x[-1:], picture_y[-1:])
    (arrow,) = [child for child in ax.texts if isinstance(child, Annotation)]
    tail, head = np.array(arrow.xyann), np.array(arrow.xy)
    # the arrow points from the start's side of the path towards the end's
    start_to_end = np.array([picture_x[-1] - picture_x[0], picture_y[-1] - picture_y[0]])
    assert float(np.dot(head - tail, start_to_end)) > 0
    assert "direction of travel" in _legend_texts(ax)


def test_the_planned_picture_point_ends_under_the_camera(record: RunRecord) -> None:
    geometry = load_rig("prototype").geometry
    (ax,) = path_figure(record, geometry).axes
    picture_x, picture_y = _xy(_line(ax, "picture point, planned"))
    assert picture_x[-1] == pytest.approx(geometry.x_camera, abs=1e-9)
    assert picture_y[-1] == pytest.approx(0.0, abs=1e-9)


def test_timing_marks_p99_and_overruns(record: RunRecord) -> None:
    over_time, histogram = timing_figure(record).axes
    samples = record.samples
    late_ms = samples["lateness_s"] * 1e3
    _assert_line(_line(over_time, "lateness"), samples["t_s"], late_ms)
    busy_ms = (samples["lateness_s"] + samples["read_s"] + samples["compute_s"]) * 1e3
    busy_ms += samples["write_s"] * 1e3
    np.testing.assert_allclose(_xy(_line(over_time, "busy"))[1], busy_ms)
    overruns = _line(over_time, "overruns")
    ticks = list(OVERRUN_TICKS)
    np.testing.assert_allclose(_xy(overruns)[0], samples["t_s"][ticks])
    np.testing.assert_allclose(_xy(overruns)[1], busy_ms[ticks])
    assert f"{len(ticks)} seen, {record.meta['timing']['overruns']} reported" in str(
        overruns.get_label()
    )
    p99_s = record.meta["timing"]["lateness_p99_s"]
    assert p99_s is not None
    p99_ms = p99_s * 1e3
    np.testing.assert_allclose(_xy(_line(over_time, "p99"))[1], [p99_ms, p99_ms])
    np.testing.assert_allclose(_xy(_line(histogram, "p99"))[0], [p99_ms, p99_ms])
    counts = sum(bar.get_height() for bar in histogram.patches if isinstance(bar, Rectangle))
    assert counts == late_ms.size
    assert "(ms)" in over_time.get_ylabel()
    assert "(ms)" in histogram.get_xlabel()
    assert "(count" in histogram.get_ylabel()
    assert any(text.startswith("overruns") for text in _legend_texts(histogram))
    period_ms = record.meta["timing"]["period_s"] * 1e3
    np.testing.assert_allclose(_xy(_line(over_time, "period"))[1], [period_ms, period_ms])
    assert "deadline" in str(_line(over_time, "period").get_label())


def test_timing_with_only_the_contract_columns(make_run: MakeRun) -> None:
    record = load_run(make_run(work_columns=False))
    record.samples["lateness_s"][7] = record.meta["timing"]["period_s"]
    (over_time, _) = timing_figure(record).axes
    assert not any(str(line.get_label()).startswith("busy") for line in over_time.get_lines())
    overruns = _line(over_time, "overruns")
    np.testing.assert_allclose(_xy(overruns)[0], [record.samples["t_s"][7]])


def test_timing_without_a_reported_p99_uses_the_samples(record: RunRecord) -> None:
    del record.meta["timing"]["lateness_p99_s"]
    (over_time, _) = timing_figure(record).axes
    expected = np.percentile(record.samples["lateness_s"], 99) * 1e3
    assert _xy(_line(over_time, "p99"))[1][0] == pytest.approx(expected)


def test_a_failed_run_still_plots(make_run: MakeRun, tmp_path: Path) -> None:
    problems = ["writing samples.csv: No space left on device", "final write retried"]
    record = load_run(make_run(fail_at=120, meta_changes={"problems": problems}))
    assert np.isnan(record.samples["ao0_v"][-1])
    assert record.samples["t_s"].size == 121
    (ax, _) = loopback_figure(record).axes
    _assert_line(_line(ax, "D/A command θ"), record.samples["t_s"], record.samples["ao0_v"])
    html = write_index(tmp_path, record, []).read_text()
    assert "<td>failed</td>" in html
    assert "board fault at tick 120" in html
    assert "final θ" not in html  # no empty rows
    assert "<td>–</td>" not in html
    assert "No space left on device; final write retried" in html


def test_figures_use_the_config_snapshot(record: RunRecord) -> None:
    record.meta["config"]["geometry"]["x_camera"] = "5.5 in"
    path_fig = next(fig for name, _, fig in run_figures(record) if name == "path.png")
    _assert_line(_line(path_fig.axes[0], "target: camera"), [5.5 * 0.0254], [0.0])


def test_index_embeds_every_png_and_the_summary(record: RunRecord) -> None:
    rendered = render_run(record)
    assert rendered.index == record.path / "figures" / "index.html"
    html = rendered.index.read_text()
    sources = re.findall(r'<img src="([^"]+)"', html)
    assert len(sources) == 4
    embedded = sorted(
        base64.b64decode(src.removeprefix("data:image/png;base64,"), validate=True)
        for src in sources
    )
    assert embedded == sorted(png.read_bytes() for png in rendered.pngs)
    for png in rendered.pngs:
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    meta = record.meta
    assert meta["final"] is not None
    p99_s = meta["timing"]["lateness_p99_s"]
    assert p99_s is not None
    for value in (
        meta["status"],
        meta["reason"],
        meta["board"],
        "<td>0.1378 in (3.500 mm)</td>",  # target x and y, in inches by default
        "<td>0.01 rad (0.573°)</td>",  # start theta
        "<td>3.3465 in (85.000 mm)</td>",  # start xoa
        f"{meta['error_pu']['x']:+.2%}",
        f"{meta['error_pu']['y']:+.2%}",
        "<th>period</th><td>10 ms</td>",
        f"<td>{meta['timing']['ticks']}</td>",
        f"<th>lateness p99</th><td>{p99_s * 1e3:.3g} ms</td>",
        f"<td>{meta['timing']['overruns']}</td>",
        "0.1.0",  # software.prctl
        "<th>operator</th><td>bench 3</td>",  # other scalar keys are shown too
    ):
        assert value in html, value
    assert "<td>–</td>" not in html and "<td></td>" not in html  # no empty rows
    assert not re.search(r"(src|href)=\"(https?:|//|/|[a-z]+\.png)", html)
    assert "<link" not in html
    assert "<script" not in html


def test_the_summary_rows_in_their_order(record: RunRecord) -> None:
    """Every fixed row, in the order an operator reads them, then the other scalars."""
    record.meta["problems"] = ["retried a write"]
    record.meta["mode"] = "pid"
    start = record.meta["start"]
    record.meta["planned"] = {
        "theta_rad": start["theta_rad"],
        "xoa_m": start["xoa_m"],
        "move_time_s": 3.6,
        "table_ticks": 361,
        "table_clipped": {"theta": 0, "xoa": 0},
    }
    record.meta["timing"]["skipped_periods"] = 1
    record.meta["times"] = {"started": "2026-12-15T07:00:51Z", "ended": None}
    assert [label for label, _ in summary_rows(record)] == [
        "status",
        "reason",
        "problems",
        "rig",
        "board",
        "mode",
        "outputs zeroed",
        "target x",
        "target y",
        "start θ",
        "start xoa",
        "planned θ",
        "planned xoa",
        "final θ",
        "final xoa",
        "picture point error x, of target x",
        "picture point error y, of target y",
        "period",
        "ticks",
        "lateness p50",
        "lateness p99",
        "lateness max",
        "overruns",
        "skipped periods",
        "started",
        "prctl version",
        "operator",
    ]
    shown = dict(summary_rows(record))
    assert shown["planned θ"] == shown["start θ"] == "0.01 rad (0.573°)"
    assert (shown["status"], shown["mode"], shown["skipped periods"]) == ("completed", "pid", "1")


def test_index_lengths_in_the_operators_unit(record: RunRecord, tmp_path: Path) -> None:
    html = write_index(tmp_path, record, [], length_unit="mm").read_text()
    assert "<th>target x</th><td>3.500 mm</td>" in html


def test_index_escapes_the_reason(make_run: MakeRun, tmp_path: Path) -> None:
    record = load_run(make_run(meta_changes={"status": "failed", "reason": "A/D <ai-error>"}))
    html = write_index(tmp_path, record, []).read_text()
    assert "A/D &lt;ai-error&gt;" in html
    assert "<td>failed</td>" in html
