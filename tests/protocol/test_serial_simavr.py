"""The simulated board (hal/serial-bridge/simavr/): the real firmware, its pty and its log.

The script starts as an operator starts it and ends cleanly on SIGTERM; the firmware's
own watchdog zeroes the outputs when the host falls silent, as the log of latched D/A
words shows in simulated time; and a `prctl run` over it lands where the same move lands
on sim://, the firmware closing the loop with the simulator's physics.
"""

from __future__ import annotations

import signal
import subprocess
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest
import serial

from prctl.boards import open_board
from prctl.boards.serial.protocol import ExchangeReply, FrameDecoder, decode_reply
from prctl.boards.serial.simavr import Latch, SimulatedBridge
from prctl.clock import MonotonicClock
from tests.protocol.pty_script import pty_script
from tests.protocol.serial_bridge_session import AVR_RIG
from tests.protocol.serial_examples import ex
from tests.protocol.simavr_board import Built
from tests.protocol.test_serial_move import ON_TIME_S, SLACK, assert_lands_as_on_sim
from tests.sim.runs import (
    PATIENT,
    RUN,
    THESIS_POINT,
    meta,
    prototype_variant,
    run_cli,
    samples,
)

#: the firmware on the simulated AVR, in wall time
pytestmark = pytest.mark.slow

SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "simavr_board.py"
ZERO_CODES = (2048, 2048)
#: the 10-bit A/D's step (PROTOCOL.md, Scaling)
AI_LSB = 10.24 / 1023


@pytest.fixture(scope="module")
def avr_rig(tmp_path_factory: pytest.TempPathFactory) -> str:
    """The prototype rig with the bridge's 10-bit A/D, patient with a loaded machine."""
    changes = {**PATIENT, "ai_bits = 12": "ai_bits = 10"}
    return str(prototype_variant(tmp_path_factory.mktemp("rig") / "avr.toml", changes))


@contextmanager
def script(tmp: Path) -> Iterator[tuple[str, Path]]:
    """scripts/simavr_board.py as an operator starts it (it builds first): pty and log."""
    log, err = tmp / "dac.log", tmp / "script.err"
    with pty_script(SCRIPT, ["--rig", "prototype", "--log", str(log)], err, 120) as path:
        yield path, log
    assert "stopped at" in err.read_text()  # the simulated board ended on SIGTERM too


def latched(log: Path) -> list[Latch]:
    words = [line.split() for line in log.read_text().splitlines()]
    return [Latch(float(w[0]) * 1e-6, (int(w[2]), int(w[3]))) for w in words if w[1] == "dac"]


def test_the_script_serves_the_firmware_on_its_pty(tmp_path: Path) -> None:
    with (
        script(tmp_path) as (path, log),
        open_board(f"serial://{path}?timeout=500ms", AVR_RIG, MonotonicClock()) as board,
    ):
        assert board.info.product == "prctl-avr/1.0"
        board.write_outputs(1.25, -0.5)
        # round((v + 5) / 10 x 4095), PROTOCOL.md's scaling, latched by /LDAC
        assert latched(log)[-1].codes == (2559, 1843)
    assert latched(log)[-1].codes == ZERO_CODES  # closing zeroed first


def test_the_firmware_zeroes_by_itself_when_the_host_falls_silent(
    simavr_built: Built, tmp_path: Path
) -> None:
    with SimulatedBridge(
        AVR_RIG, simavr_built.program, simavr_built.firmware, tmp_path / "dac.log"
    ) as bridge:
        board = open_board(f"serial://{bridge.path}?timeout=500ms", AVR_RIG, MonotonicClock())
        board.write_outputs(2.0, -3.0)
        deadline = time.monotonic() + 20  # the simulated AVR may run slow on a busy machine
        while bridge.latched()[-1].codes != ZERO_CODES and time.monotonic() < deadline:
            time.sleep(0.05)
        driven, zeroed = bridge.latched()[-2:]
        board.close()
    assert driven.codes == (2867, 819)
    assert zeroed.codes == ZERO_CODES
    # PROTOCOL.md, Watchdog: more than 50 ms after the last accepted request, on the 1 ms
    # tick, plus a turn of the main loop; the request came 0.45 ms before its latch
    assert 0.049 < zeroed.t_s - driven.t_s < 0.052


def test_the_timestamp_counts_the_avrs_microseconds(simavr_built: Built, tmp_path: Path) -> None:
    with SimulatedBridge(
        AVR_RIG, simavr_built.program, simavr_built.firmware, tmp_path / "dac.log"
    ) as bridge:
        port = serial.serial_for_url(bridge.path, baudrate=1_000_000, timeout=2.0)
        replies = []
        for _ in range(3):
            port.write(ex("exchange-request"))
            [frame] = FrameDecoder().feed(port.read(20))
            replies.append(decode_reply(frame))
            time.sleep(0.02)
        port.close()
        latches = bridge.latched()[-3:]
    stamps = [r.timestamp_us * 1e-6 for r in replies if isinstance(r, ExchangeReply)]
    # the device's microseconds are the AVR's: each D/A latch comes a fixed time (the four
    # conversions) after its timestamp, so both advance alike, to the microsecond or so
    for k in (1, 2):
        assert stamps[k] - stamps[0] == pytest.approx(latches[k].t_s - latches[0].t_s, abs=5e-6)
    assert stamps[2] - stamps[1] > 1e-3  # a round trip apart at least


def test_a_move_over_the_firmware_lands_as_on_sim(tmp_path: Path, avr_rig: str) -> None:
    sim_result, sim_dir = run_cli(tmp_path / "sim", "--virtual-time", rig=avr_rig)
    assert sim_result.returncode == 0 and sim_dir is not None, sim_result.stderr
    with script(tmp_path) as (path, log):
        board = f"serial://{path}?{SLACK}"
        result, run_dir = run_cli(tmp_path / "serial", "--board", board, rig=avr_rig)
    assert result.returncode == 0, result.stdout + result.stderr
    assert run_dir is not None
    m = meta(run_dir)
    assert (m["status"], m["outputs_zeroed"]) == ("completed", True)
    assert m["board_info"]["product"] == "prctl-avr/1.0"
    s = samples(run_dir)
    moving = np.flatnonzero(s["phase"] == "move")[:-1]
    # each tick's loop-back reads the D/A the firmware latched the tick before
    for ai, ao in (("ai0_v", "ao0_v"), ("ai2_v", "ao1_v")):
        assert s[ai][moving + 1] == pytest.approx(s[ao][moving], abs=1.5 * AI_LSB)
    assert len({w.codes for w in latched(log)}) > 100  # the firmware drove the plant
    on_time = s["lateness_s"][moving] + s["read_s"][moving] + s["write_s"][moving]
    if m["timing"]["overruns"] == 0 and on_time.max() < ON_TIME_S:
        assert_lands_as_on_sim(m["error_pu"], meta(sim_dir)["error_pu"])


def test_killing_prctl_run_mid_move_the_firmware_zeroes_by_itself(
    tmp_path: Path, avr_rig: str
) -> None:
    with script(tmp_path) as (path, log):
        run = subprocess.Popen(
            [*RUN, "--rig", avr_rig, *THESIS_POINT, "--yes", "--board", f"serial://{path}?{SLACK}"],
            cwd=tmp_path,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        try:
            deadline = time.monotonic() + 60
            while len({w.codes for w in latched(log)}) < 20 and time.monotonic() < deadline:
                time.sleep(0.05)  # until the move is under way
            run.send_signal(signal.SIGKILL)  # no chance to zero: the device must
        finally:
            run.wait(timeout=10)
        deadline = time.monotonic() + 30  # a second of the AVR's time, on a busy machine
        while latched(log)[-1].codes != ZERO_CODES and time.monotonic() < deadline:
            time.sleep(0.1)
        words = latched(log)
    assert len({w.codes for w in words}) >= 20, "the move never started"
    driven, zeroed = words[-2:]
    assert driven.codes != ZERO_CODES
    assert zeroed.codes == ZERO_CODES
    # the device watchdog (the URL's `watchdog=1s`), in the firmware's own time
    assert 0.999 < zeroed.t_s - driven.t_s < 1.002
