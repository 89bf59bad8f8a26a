"""The double's A/D answered by the rig's plant (plant_server.py, FAKE_ULDAQ_PLANT): it
moves under single-point writes and under a D/A scan, with sim://'s physics, and plays a
scan on to its 0 V tail after the host is killed."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import textwrap
import time
from pathlib import Path
from typing import Any

import pytest

from prctl.config import load_rig
from prctl.plan.planner import Pose
from prctl.plant import Plant
from prctl.plant.electronics import motor_volts
from tests.doubles.libuldaq import harness
from tests.protocol.libuldaq_double.child import PRELUDE, SERIAL, log_lines, run

PLANT = PRELUDE + textwrap.dedent(
    """
    import time
    from uldaq import (
        AInScanFlag, AOutScanFlag, ScanOption, ScanStatus, WaitType, create_float_buffer,
    )
    device = open_first()
    ai, ao = device.get_ai_device(), device.get_ao_device()
    BIP10 = Range.BIP10VOLTS

    def read():
        return [ai.a_in(ch, AiInputMode.SINGLE_ENDED, Range.BIP5VOLTS, AInFlag.DEFAULT)
                for ch in range(4)]

    def write(a, b):
        ao.a_out_list(0, 1, [BIP10, BIP10], AOutListFlag.DEFAULT, [a, b])

    def table(volts, n, tail):
        buf = create_float_buffer(2, n + tail)
        for k in range(n):
            buf[2 * k], buf[2 * k + 1] = volts
        return buf
    """
)

#: what the 16-bit D/A puts out for 3 V on +-10 V
DAC_3V = -10 + round(13 * 65536 / 20) * 20 / 65536


def test_single_point_writes_move_the_plant_and_a_d_0_and_2_read_the_d_a_back() -> None:
    with harness.plant_server() as plant:
        reads = run(
            PLANT[len(PRELUDE) :]
            + textwrap.dedent(
                """
                reads = [read()]
                write(3.0, 3.0)
                time.sleep(0.3)
                reads.append(read())
                write(0.0, 0.0)
                device.disconnect()
                device.release()
                print(json.dumps(reads))
                """
            ),
            {**plant.env, "FAKE_ULDAQ_AI": "1,1,1,1"},  # a plant overrides the script
        )
        state = plant.state()
    rest, moving = reads
    assert rest == [0.0, 0.0, 0.0, 0.0]  # home: both pots at 0 V
    assert (moving[0], moving[2]) == (DAC_3V, DAC_3V)
    assert moving[1] > 0.02 and moving[3] > 0.02  # both joints went up their pots
    rig = load_rig("model")
    assert state["theta"] > 0.005 and state["xoa"] > rig.geometry.xoa_home
    assert state["dac"][:2] == [0.0, 0.0]


@pytest.mark.slow
def test_a_d_a_scan_drives_the_plant_at_its_sample_times_with_sim_physics() -> None:
    with harness.plant_server() as plant:
        rows = run(
            PLANT[len(PRELUDE) :]
            + textwrap.dedent(
                """
                buf = table((-3.0, -3.0), 40, 20)
                abuf = create_float_buffer(4, 60)
                ai.a_in_scan(0, 3, AiInputMode.SINGLE_ENDED, Range.BIP5VOLTS, 60, 100.0,
                             ScanOption.DEFAULTIO, AInScanFlag.DEFAULT, abuf)
                ao.a_out_scan(0, 1, BIP10, 60, 100.0, ScanOption.DEFAULTIO,
                              AOutScanFlag.DEFAULT, buf)
                ao.scan_wait(WaitType.WAIT_UNTIL_DONE, 5.0)
                ai.scan_wait(WaitType.WAIT_UNTIL_DONE, 5.0)
                rows = [list(abuf[4 * k : 4 * k + 4]) for k in range(60)]
                device.disconnect()
                device.release()
                print(json.dumps(rows))
                """
            ),
            plant.env,
        )
        time.sleep(1.0)  # the plant coasts to rest after the table
        state = plant.state()
    # the A/D scan started just before the D/A scan: its loop-back channels show the
    # table, shifted by at most one sample; the pots follow the joints down
    loop_back = [row[0] for row in rows]
    assert loop_back.count(-DAC_3V) in (39, 40) and set(loop_back) == {0.0, -DAC_3V}
    pots = [row[1] for row in rows]
    assert pots[0] == 0.0 and pots[45] < -0.05 and pots[59] <= pots[45]
    # the same physics as sim://: 40 periods at -3 V then 0 V until the plant rests
    rig = load_rig("model")
    reference = Plant(rig, Pose(theta=0.0, xoa=rig.geometry.xoa_home))
    volts = motor_volts(rig, (-DAC_3V, -DAC_3V))
    for _ in range(40):
        reference.advance(*volts, rig.control.period)
    for _ in range(300):
        reference.advance(0.0, 0.0, rig.control.period)
    assert reference.at_rest
    assert state["theta"] == pytest.approx(reference.theta, abs=1e-9)
    assert state["xoa"] == pytest.approx(reference.xoa, abs=1e-9)


@pytest.mark.slow
def test_a_killed_host_leaves_the_plant_playing_its_scan_to_the_0v_tail(log: Path) -> None:
    code = PLANT + textwrap.dedent(
        """
        buf = table((-3.0, 2.0), 160, 40)  # 2 s: the kill at 0.15 s lands well inside
        ao.a_out_scan(0, 1, BIP10, 200, 100.0, ScanOption.DEFAULTIO, AOutScanFlag.DEFAULT, buf)
        print("started", flush=True)
        while True:  # a host polling its board, until it is killed
            ao.get_scan_status()
            time.sleep(0.01)
        """
    )
    with harness.plant_server() as plant:
        env = harness.child_env({**plant.env, "FAKE_ULDAQ_LOG": str(log)})
        child = subprocess.Popen(
            [sys.executable, "-c", code], env=env, stdout=subprocess.PIPE, text=True
        )
        assert child.stdout is not None
        assert child.stdout.readline() == "started\n"
        time.sleep(0.15)
        os.kill(child.pid, signal.SIGKILL)
        child.wait()
        deadline = time.monotonic() + 10
        while "aoscan-end" not in log.read_text() and time.monotonic() < deadline:
            time.sleep(0.05)
        state = plant.state()
    lines = log_lines(log)
    gone = next(i for i, line in enumerate(lines) if line.startswith("plant: the host"))
    before = [line.split() for line in lines[:gone] if line.startswith("aoscan-played")]
    after = [line.split() for line in lines[gone:] if line.startswith("aoscan-played")]
    # the dead host's double logged the first samples, the plant server the rest
    assert before and after
    indices = [int(p[2]) for p in before + after]
    assert indices == list(range(200))
    assert [p[4] for p in after[-40:]] == ["0.000000,0.000000"] * 40
    assert lines[-1].startswith(f"aoscan-end {SERIAL} 200 ")
    assert lines[-1].endswith(" 0.000000,0.000000")
    assert state["dac"][:2] == [0.0, 0.0]


def _prctl_run(tmp_path: Path, env: dict[str, str]) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [
            sys.executable,
            "-m",
            "prctl",
            "run",
            "--rig",
            "model",
            "--board",
            "uldaq://",
            "--yes",
            "--no-rt",
            "--move-time",
            "1",
            "--runs-dir",
            str(tmp_path / "runs"),
        ],
        # --pacing auto plays board-paced on the double now: one A/D scan per USB packet
        # (the USB-1608G's SINGLEIO at 100 Hz) so rows come within control.max_gap
        env=harness.child_env({"FAKE_ULDAQ_AI_BURST": "4", **env}),
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )


@pytest.mark.slow
def test_a_prctl_run_on_uldaq_moves_the_plant(tmp_path: Path) -> None:
    with harness.plant_server() as plant:
        proc = _prctl_run(tmp_path, plant.env)
        state = plant.state()
    assert proc.returncode == 0, proc.stdout + proc.stderr
    rig = load_rig("model")
    assert abs(state["theta"]) > 0.01 or abs(state["xoa"] - rig.geometry.xoa_home) > 0.001
    [record] = (tmp_path / "runs").iterdir()
    meta: dict[str, Any] = json.loads((record / "meta.json").read_text())
    assert meta["board_info"]["backend"] == "uldaq"
    assert meta["final"] != meta["start"]  # the pots the record read moved too


def test_the_plant_server_outlives_a_host_killed_before_its_reply() -> None:
    with harness.plant_server() as plant:
        for _ in range(3):  # each asks for 3000 scans and is gone before the answer
            with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as host:  # no reply read
                host.connect(str(plant.socket))
                now = time.monotonic()
                write = f"ao {SERIAL} {now!r} 3 3\n"
                reads = f"ais {SERIAL} {now!r} 0.001 3000 0 3\n"
                host.sendall(f"hello -\n{write}{reads}".encode())
        time.sleep(0.5)
        # whichever of its requests the server had answered when it found the host
        # gone, it still serves (a server that died with its host fails here)
        assert set(plant.state()) == {"t", "theta", "xoa", "dac", "scan_end"}
