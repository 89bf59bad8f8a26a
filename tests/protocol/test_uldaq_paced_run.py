"""`prctl run --board uldaq:// --pacing ...` on the libuldaq double with its plant.

Board pacing keeps the move on the device's crystal: a `prctl run` stopped (SIGSTOP)
for 150 ms mid-move plays the same D/A samples, and lands where an unstalled move
does; a killed one leaves the scan to end on its 0 V tail (the plant server, which
outlives the host, logs it: tests/doubles/libuldaq/README.md). A device without a D/A
pacer refuses `--pacing board` in one line, and `auto` falls back to the host.
`FAKE_ULDAQ_AI_BURST=4`: one four-channel A/D scan per USB packet, as the USB-1608G's
SINGLEIO configuration suggests at 100 Hz, so rows come within `control.max_gap`.
"""

from __future__ import annotations

import csv
import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.doubles.libuldaq import harness

SERIAL = "01ABCDEF"


def command(runs: Path, pacing: str) -> list[str]:
    return [
        sys.executable, "-m", "prctl", "run", "--rig", "prototype", "--board", "uldaq://",
        "--yes", "--no-rt", "--runs-dir", str(runs), "--pacing", pacing,
    ]  # fmt: skip


def start(tmp: Path, pacing: str, **env: str) -> tuple[subprocess.Popen[str], Path]:
    """`prctl run` against a plant of its own (the server must outlive the caller's
    `with`, so the caller holds it); the runs directory."""
    runs = tmp / "runs"
    proc = subprocess.Popen(
        command(runs, pacing),
        env=harness.child_env({"FAKE_ULDAQ_LOG": str(tmp / "uldaq.log"), **env}),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    return proc, runs


def record(runs: Path) -> tuple[list[dict[str, str]], dict[str, object]]:
    (run,) = runs.iterdir()
    with (run / "samples.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    return rows, json.loads((run / "meta.json").read_text())


def wait_for_move(tmp: Path) -> None:
    """Until the D/A scan has started (the double logs the call)."""
    log = tmp / "uldaq.log"
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        if log.exists() and "ulAOutScan " in log.read_text():
            return
        time.sleep(0.01)
    raise AssertionError("the D/A scan did not start within 60 s")


def played(tmp: Path) -> list[str]:
    """The volts of every D/A scan sample the double (or its plant server) logged."""
    lines = (tmp / "uldaq.log").read_text().splitlines()
    return [line.split()[4] for line in lines if line.startswith("aoscan-played ")]


def move(tmp: Path, stall_s: float | None) -> tuple[list[str], list[dict[str, str]], list[str]]:
    """A board-paced move, optionally SIGSTOPped for `stall_s` 1 s into its scan."""
    tmp.mkdir()
    with harness.plant_server(rig="prototype") as plant:
        proc, runs = start(tmp, "board", FAKE_ULDAQ_AI_BURST="4", **plant.env)
        if stall_s is not None:
            wait_for_move(tmp)
            time.sleep(1.0)
            proc.send_signal(signal.SIGSTOP)
            time.sleep(stall_s)
            proc.send_signal(signal.SIGCONT)
        out, err = proc.communicate(timeout=120)
        assert proc.returncode == 0, out + err
    rows, _meta = record(runs)
    return played(tmp), rows, out.splitlines()


def counts(line: str) -> list[float]:
    """`error in A/D counts: theta -1.3, xoa -4.0` -> [-1.3, -4.0]."""
    return [float(part.split()[-1]) for part in line.split(":", 1)[1].split(",")]


@pytest.mark.slow
def test_a_stalled_host_changes_nothing_the_board_plays(tmp_path: Path) -> None:
    calm_played, calm_rows, calm_out = move(tmp_path / "calm", None)
    held_played, held_rows, held_out = move(tmp_path / "held", 0.15)
    assert len(calm_played) == len(held_played) > 400
    assert held_played == calm_played  # every D/A sample, at 16 bits
    outputs = [(r["ao0_v"], r["ao1_v"]) for r in held_rows]
    assert outputs == [(r["ao0_v"], r["ao1_v"]) for r in calm_rows]
    assert [r["t_s"] for r in held_rows] == [r["t_s"] for r in calm_rows]  # the board's time
    calm_err = counts(next(s for s in calm_out if s.startswith("error in A/D counts")))
    held_err = counts(next(s for s in held_out if s.startswith("error in A/D counts")))
    assert held_err == pytest.approx(calm_err, abs=0.1)


@pytest.mark.slow
def test_a_killed_host_leaves_the_scan_to_end_on_its_0_v_tail(tmp_path: Path) -> None:
    with harness.plant_server(rig="prototype") as plant:
        proc, _runs = start(tmp_path, "board", FAKE_ULDAQ_AI_BURST="4", **plant.env)
        wait_for_move(tmp_path)
        time.sleep(1.0)
        proc.kill()
        proc.communicate(timeout=30)
        log = tmp_path / "uldaq.log"
        deadline = time.monotonic() + 30
        while "aoscan-end" not in log.read_text() and time.monotonic() < deadline:
            time.sleep(0.1)
        state = plant.state()
    lines = log.read_text().splitlines()
    gone = next(i for i, line in enumerate(lines) if line.startswith("plant: the host"))
    start_line = next(line for line in lines if line.startswith("ulAOutScan "))
    samples = int(start_line.split()[5])
    end = lines[-1].split()
    assert end[:3] == ["aoscan-end", SERIAL, str(samples)]
    assert end[4] == "0.000000,0.000000"  # the D/A holds 0 V for good
    assert [line.split()[2] for line in lines if line.startswith("aoscan-played")] == [
        str(k) for k in range(samples)
    ]  # the host logged some, the plant the rest: every sample once
    assert 0 < gone < len(lines) - 1
    assert state["dac"][:2] == [0.0, 0.0]


def test_without_a_d_a_pacer_board_pacing_is_refused_and_auto_falls_back(
    tmp_path: Path,
) -> None:
    with harness.plant_server(rig="prototype") as plant:
        env = {"FAKE_ULDAQ_NO_PACER": "ao", **plant.env}
        proc, runs = start(tmp_path / "board", "board", **env)
        out, err = proc.communicate(timeout=120)
        assert proc.returncode == 2, out + err
        assert err.strip().splitlines() == [
            "error: --pacing board: the USB-1608GX-2AO's D/A has no pacer; "
            "use --pacing host or auto"
        ]
        assert "ulAOutScan" not in (tmp_path / "board" / "uldaq.log").read_text()
        proc, runs = start(tmp_path / "auto", "auto", **env)
        out, err = proc.communicate(timeout=120)
    assert (
        "pacing: host (auto: the board cannot pace: the USB-1608GX-2AO's D/A has no pacer)" in out
    )
    _rows, meta = record(runs)
    assert json.dumps(meta).count("has no pacer") >= 1
