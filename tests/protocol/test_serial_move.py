"""A whole move over the serial bridge lands where the same move on sim:// lands.

Once in this process on a shared virtual clock (the backend on the emulator's pty),
and once as an operator runs it: `scripts/serial_emulator.py` in one process, `prctl
run --board serial:///dev/pts/N` in another, both on the real clock.

The two boards differ on purpose in one way: the bridge's converters are 2**n-step
ones scaled by the protocol's nominal mapping, so its readings sit up to one LSB high
and its D/A commands up to one LSB low (PROTOCOL.md, Scaling). Open-loop playback is
sensitive to that at break-away (docs/design.md §5), hence "within 2 % per unit of sim://"
rather than equal.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest

from prctl.boards import open_board
from prctl.boards.serial.emulator import SerialEmulator
from prctl.clock import VirtualClock
from prctl.config import load_rig
from prctl.records.schema import ErrorMeta
from prctl.runner import MoveOptions, RunResult, Target, run_move
from tests.protocol.pty_script import pty_script
from tests.sim.runs import INCH, meta, run_cli, samples

#: wall-time moves over the emulator
pytestmark = pytest.mark.slow

SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "serial_emulator.py"
TARGET = Target(0.1378 * INCH, 0.1378 * INCH)  # the thesis's set point
LSB = 10.0 / 4096
#: replies are not what is measured here: a loaded machine must not fail the move (the
#: longest timeout the URL takes, and a device watchdog as long, so that a pty held up
#: for tens of milliseconds trips neither; in real time the rig is the patient one, whose
#: max_gap a stall does not reach either)
SLACK = "timeout=1s&watchdog=1s"
#: a real-time move lands as on sim:// only if each tick's I/O was done about when the
#: table meant it to be: within half a period of its due time (moves whose slowest tick
#: took 2.4 to 4.6 ms landed on the same A/D count as those on an idle machine)
ON_TIME_S = 0.005


def assert_lands_as_on_sim(serial_error: ErrorMeta, sim_error: ErrorMeta) -> None:
    assert serial_error["x"] == pytest.approx(sim_error["x"], abs=0.02), "x"
    assert serial_error["y"] == pytest.approx(sim_error["y"], abs=0.02), "y"


def move(url: str, tmp: Path, clock: VirtualClock) -> RunResult:
    rig = load_rig("prototype")
    with open_board(url, rig, clock) as board:
        return run_move(rig, board, clock, TARGET, MoveOptions(runs_dir=tmp))


def test_a_move_over_the_emulator_in_virtual_time(tmp_path: Path) -> None:
    on_sim = move("sim://", tmp_path / "sim", VirtualClock())
    clock = VirtualClock()
    with SerialEmulator(load_rig("prototype"), clock) as emulator:
        over_serial = move(f"serial://{emulator.path}?{SLACK}", tmp_path, clock)
        assert emulator.outputs == (0.0, 0.0)
    assert (over_serial.status, on_sim.status) == ("completed", "completed")
    assert over_serial.meta["outputs_zeroed"] is True
    # what the link survived is in the record: in virtual time no reply is late
    assert over_serial.meta["board_counts"] == {
        "rx_discarded": 0,
        "idle_trips": 0,
        "late_replies": 0,
    }
    assert on_sim.meta["board_counts"] == {}  # the simulator has no link to count
    assert_lands_as_on_sim(over_serial.meta["error_pu"], on_sim.meta["error_pu"])
    s = samples(over_serial.run_dir)
    moving = np.flatnonzero(s["phase"] == "move")[:-1]
    # each tick's loop-back reads the D/A written the tick before, settled
    for ai, ao in (("ai0_v", "ao0_v"), ("ai2_v", "ao1_v")):
        assert s[ai][moving + 1] == pytest.approx(s[ao][moving], abs=1.5 * LSB)
    assert np.ptp(s["ao0_v"][moving]) > 0.1  # and the outputs did change


@contextmanager
def emulator_process(tmp: Path) -> Iterator[str]:
    """The script as an operator starts it; its pty path. It must end cleanly on SIGTERM."""
    with pty_script(SCRIPT, ["--rig", "prototype"], tmp / "emulator.err", 60) as path:
        yield path


def test_prctl_run_over_the_emulator_script_in_real_time(tmp_path: Path, patient_rig: str) -> None:
    sim_result, sim_dir = run_cli(tmp_path / "sim", "--virtual-time")
    assert sim_result.returncode == 0 and sim_dir is not None, sim_result.stderr
    with emulator_process(tmp_path) as path:
        # SCHED_FIFO 40 by default where permitted (CI runs as root), the emulator at 41, so
        # other work on the machine delays neither; refused, the move runs as before
        board = f"serial://{path}?{SLACK}"
        result, run_dir = run_cli(tmp_path / "serial", "--board", board, rig=patient_rig)
    assert result.returncode == 0, result.stdout + result.stderr
    assert run_dir is not None
    m = meta(run_dir)
    assert (m["status"], m["board"], m["outputs_zeroed"]) == (
        "completed",
        f"serial://{path}?{SLACK}",
        True,
    )
    # On a loaded machine a pty's kernel worker can hold a reply for tens of
    # milliseconds, and the emulator's plant, on the real clock, runs on under the
    # outputs of the tick before: the landing then differs from the simulator's by as
    # much as the stall cost. Where every tick was on time it must not.
    s = samples(run_dir)
    moving = s["phase"] == "move"
    done_after = s["lateness_s"][moving] + s["read_s"][moving] + s["write_s"][moving]
    if m["timing"]["overruns"] == 0 and done_after.max() < ON_TIME_S:
        assert_lands_as_on_sim(m["error_pu"], meta(sim_dir)["error_pu"])
