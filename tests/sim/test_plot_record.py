"""`prctl run --plot` and `prctl plot` on real simulated records: the figures hold the
record's own columns, read back here by an independent parser (tests/sim/runs.py)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from numpy.typing import NDArray

from prctl.config import load_rig
from prctl.figures.render import run_figures
from prctl.records.reader import load_run
from tests.sim.runs import meta, run_cli, samples

#: whole moves and figures through the command line
pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def plotted(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, str]:
    """A virtual-time move run with --plot; its directory and stdout."""
    result, run_dir = run_cli(tmp_path_factory.mktemp("runs"), "--virtual-time", "--plot")
    assert result.returncode == 0, result.stderr
    assert run_dir is not None
    return run_dir, result.stdout


def test_run_plot_draws_the_figures_and_still_prints_the_run_last(
    plotted: tuple[Path, str],
) -> None:
    run_dir, stdout = plotted
    lines = stdout.strip().splitlines()
    assert lines[-1] == str(run_dir)
    assert f"figures: {run_dir / 'figures' / 'index.html'}" in lines
    names = sorted(p.name for p in (run_dir / "figures").iterdir())
    assert names == ["index.html", "joints.png", "loopback.png", "path.png", "timing.png"]


def test_the_figures_hold_the_records_columns(plotted: tuple[Path, str]) -> None:
    run_dir, _ = plotted
    figures = {name: fig for name, _, fig in run_figures(load_run(run_dir))}

    def ydata(name: str, axes: int, label_start: str) -> NDArray[np.float64]:
        lines = figures[name].axes[axes].get_lines()
        (line,) = [ln for ln in lines if str(ln.get_label()).startswith(label_start)]
        return np.asarray(line.get_ydata(), dtype=np.float64)

    s = samples(run_dir)
    table = np.loadtxt(run_dir / "table.csv", delimiter=",", skiprows=1)
    np.testing.assert_array_equal(ydata("joints.png", 0, "measured"), s["theta_rad"])
    np.testing.assert_array_equal(ydata("joints.png", 2, "planned"), table[:, 3])
    np.testing.assert_array_equal(ydata("loopback.png", 0, "θ command read back"), s["ai0_v"])
    np.testing.assert_array_equal(ydata("loopback.png", 1, "D/A command xoa"), s["ao1_v"])
    np.testing.assert_array_equal(ydata("timing.png", 0, "lateness"), s["lateness_s"] * 1e3)
    geometry = load_rig("prototype").geometry
    y_path = ydata("path.png", 0, "picture point, measured")
    final_y = geometry.l1 * np.sin(s["theta_rad"][-1]) + meta(run_dir)["target"]["y_m"]
    assert y_path[-1] == pytest.approx(final_y)
    assert ydata("path.png", 0, "target: camera").tolist() == [0.0]


def test_the_index_summarises_the_run(plotted: tuple[Path, str]) -> None:
    run_dir, _ = plotted
    m = meta(run_dir)
    html = (run_dir / "figures" / "index.html").read_text()
    assert "<td>completed</td>" in html
    assert f"{m['error_pu']['x']:+.2%}" in html
    assert f"<td>{m['final']['theta_rad']:.4g} rad (" in html
    assert f"<td>{m['timing']['ticks']}</td>" in html


def test_an_aborted_run_is_plotted_too(tmp_path: Path) -> None:
    board = "sim://?fault=stuck-pot&at=1"
    result, run_dir = run_cli(tmp_path, "--virtual-time", "--plot", "--board", board)
    assert result.returncode == 1
    assert run_dir is not None
    html = (run_dir / "figures" / "index.html").read_text()
    assert "<td>aborted</td>" in html
    assert f"<td>{meta(run_dir)['reason']}</td>" in html
    assert "potentiometer readings unchanged" in html


def test_run_plot_shows_lengths_in_the_unit_the_target_was_typed_in(tmp_path: Path) -> None:
    result, run_dir = run_cli(tmp_path, "--virtual-time", "--plot", x="3.5mm", y="3.5mm")
    assert result.returncode == 0, result.stderr
    assert run_dir is not None
    html = (run_dir / "figures" / "index.html").read_text()
    assert "<th>target x</th><td>3.500 mm</td>" in html
    assert " in (" not in html
