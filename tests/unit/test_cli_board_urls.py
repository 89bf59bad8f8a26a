"""What `check-config` and `run` refuse in a board URL before anything opens, for each
backend, and what a move on the simulator leaves unloaded (the vendor libraries)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from tests.unit.cli import one_error_line, prctl, rig_with_board

#: a URL each backend refuses by its own options, and what it says
REFUSED = [
    ("sim://?noise=2", "board URL 'sim://?noise=2': noise must be from 0 to 1 V, got '2'"),
    ("serial://", "board URL 'serial://': no device path; expected serial:///dev/ttyACM0"),
    (
        "uldaq://?index=x",
        "board URL 'uldaq://?index=x': index='x' is not a device number from 0",
    ),
]


@pytest.mark.parametrize(("url", "said"), REFUSED)
def test_check_config_refuses_the_rigs_board_url(tmp_path: Path, url: str, said: str) -> None:
    result = prctl("check-config", rig_with_board(tmp_path, url))
    assert result.returncode == 2, result.stderr
    assert one_error_line(result).startswith(f"error: {said}")


@pytest.mark.parametrize(("url", "said"), REFUSED)
def test_run_refuses_the_board_url_before_anything_opens(
    tmp_path: Path, url: str, said: str
) -> None:
    runs = tmp_path / "runs"
    result = prctl("run", "--rig", "prototype", "--board", url, "--yes", "--runs-dir", runs)
    assert result.returncode == 2, result.stderr
    assert one_error_line(result).startswith(f"error: {said}")
    assert not runs.exists()


@pytest.mark.parametrize("url", ["uldaq://", "serial:///dev/ttyACM0"])
def test_virtual_time_is_refused_on_a_board_that_keeps_real_time(tmp_path: Path, url: str) -> None:
    runs = tmp_path / "runs"
    result = prctl(
        *("run", "--rig", "prototype", "--board", url, "--virtual-time", "--yes"),
        *("--runs-dir", runs),
    )
    assert result.returncode == 2, result.stderr
    scheme = url.split(":")[0]
    assert one_error_line(result) == (
        f"error: --virtual-time: simulated time drives only the simulator, not {scheme}://; "
        "drop --virtual-time or use --board sim://"
    )
    assert not runs.exists() or not any(runs.iterdir())


def test_a_move_on_the_simulator_loads_no_vendor_library(tmp_path: Path) -> None:
    runs = tmp_path / "runs"
    argv = ["prctl", "run", "--rig", "prototype", "--board", "sim://", "--virtual-time"]
    code = (
        "import sys\n"
        f"sys.argv = {[*argv, '--yes', '--runs-dir', str(runs)]!r}\n"
        "from prctl.cli.app import main\n"
        "try:\n    main()\nexcept SystemExit as end:\n    code = end.code\n"
        "loaded = [m for m in ('uldaq', 'serial') if m in sys.modules]\n"
        "print('EXIT', code, 'LOADED', loaded)\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True
    )
    assert "EXIT 0 LOADED []" in out.stdout, out.stdout[-500:] + out.stderr[-500:]
    assert len(list(runs.iterdir())) == 1
