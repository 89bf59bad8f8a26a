"""The uldaq backend's paced playback (prctl.boards.mcc.playback) on the libuldaq double.

Each scenario runs in a child (tests/doubles/libuldaq/harness.py) that opens a board
with the double's plant behind its A/D, plays a table on the device's pacers, and
prints the rows as JSON; the test compares them with the table and the double's log.
`FAKE_ULDAQ_AI_BURST=4` (one four-channel scan per USB packet, as the USB-1608G's
SINGLEIO configuration suggests at 100 Hz) keeps rows coming every period; the
double's default of 128 samples is tested too, the rows then coming in bursts.
"""

from __future__ import annotations

import json
import textwrap
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from tests.doubles.libuldaq import harness

SERIAL = "01ABCDEF"

CHILD = """\
import json, time
import numpy as np
import prctl.boards.mcc as mcc
from prctl.boards import parse_board_url
from prctl.clock import MonotonicClock
from prctl.config import load_rig
from prctl.errors import BoardError

rig = load_rig("prototype")
board = mcc.open_board(parse_board_url("uldaq://"), rig, MonotonicClock())
n = 50
i = np.arange(n)
TABLE = np.stack([2.0 * np.sin(i / 8.0), -1.5 * np.sin(i / 5.0)], axis=1)
TABLE[-3:] = 0.0

def play(playback, until=None):
    \"\"\"Every row until the table is played (or `until` rows), and each poll's size.\"\"\"
    first, inputs, outputs, polls = [], [], [], []
    deadline = time.monotonic() + 5.0
    while not playback.finished and time.monotonic() < deadline:
        rows = playback.poll()
        polls.append(len(rows))
        if len(rows):
            first.append(rows.first_index)
            inputs += rows.inputs.tolist()
            outputs += rows.outputs.tolist()
        if until is not None and len(inputs) >= until:
            break
        time.sleep(0.01)
    return {"first": first, "inputs": inputs, "outputs": outputs, "polls": polls}
"""


@pytest.fixture(scope="module")
def plant() -> Iterator[harness.PlantServer]:
    harness.build()
    with harness.plant_server(rig="prototype") as server:
        yield server


def child(code: str, plant: harness.PlantServer, log: Path, **env: str) -> Any:
    proc = harness.run_python(
        CHILD + textwrap.dedent(code),
        {**plant.env, "FAKE_ULDAQ_LOG": str(log), "FAKE_ULDAQ_AI_BURST": "4", **env},
    )
    return json.loads(harness.assert_ok(proc).splitlines()[-1])


def table() -> list[list[float]]:
    import numpy as np

    i = np.arange(50)
    rows = np.stack([2.0 * np.sin(i / 8.0), -1.5 * np.sin(i / 5.0)], axis=1)
    rows[-3:] = 0.0
    return [[float(a), float(b)] for a, b in rows]


def scan_lines(log: Path) -> list[str]:
    return [
        line
        for line in log.read_text().splitlines()
        if line.split()[0] in {"ulAInScan", "ulAOutScan", "aoscan-end", "aoscan-stop",
                               "ulAOutScanStop", "ulAInScanStop", "ulAOutArray"}
    ]  # fmt: skip


def test_a_table_plays_on_the_pacers_row_by_row(plant: harness.PlantServer, tmp_path: Path) -> None:
    log = tmp_path / "uldaq.log"
    out = child(
        """
        refusal = board.pacing_refusal(0.01, n)
        playback = board.start_paced(TABLE, 0.01)
        rows = play(playback)
        board.close()
        print(json.dumps({"refusal": refusal, "rate": playback.rate_hz, **rows}))
        """,
        plant,
        log,
    )
    assert out["refusal"] is None
    assert out["rate"] == 100.0
    expected = table()
    assert out["outputs"] == expected  # every row once, in order, from sample 0
    assert out["first"][0] == 0
    # A/D 0 and 2 loop back D/A 0 and 1: row k reads what sample k - 1 put out
    loop_back = [[row[0], row[2]] for row in out["inputs"]]
    assert loop_back[0] == pytest.approx([0.0, 0.0], abs=1e-3)
    assert loop_back[1:] == [pytest.approx(row, abs=1e-3) for row in expected[:-1]]
    assert max(out["polls"]) < 10  # rows come a few at a time, not at the end
    lines = scan_lines(log)
    starts = [line.split()[0] for line in lines if line.startswith("ul") and "Scan " in line]
    assert starts == ["ulAInScan", "ulAOutScan"]  # the A/D first: it reads before each output
    assert any(line.startswith(f"aoscan-end {SERIAL} 50 ") for line in lines)
    assert lines[-1].endswith("0.000000,0.000000 -> 0")


def test_rows_in_the_libraries_packet_bursts_are_the_same_rows(
    plant: harness.PlantServer, tmp_path: Path
) -> None:
    out = child(
        """
        rows = play(board.start_paced(TABLE, 0.01))
        board.close()
        print(json.dumps(rows))
        """,
        plant,
        tmp_path / "uldaq.log",
        FAKE_ULDAQ_AI_BURST="128",
    )
    assert out["outputs"] == table()
    assert max(out["polls"]) >= 32  # 128 samples of 4 channels at a time
    assert 0 in out["polls"]


def test_zero_mid_table_stops_both_scans_then_writes_0_v(
    plant: harness.PlantServer, tmp_path: Path
) -> None:
    log = tmp_path / "uldaq.log"
    out = child(
        """
        playback = board.start_paced(TABLE, 0.01)
        rows = play(playback, until=10)
        board.zero()
        playback.stop()  # idempotent
        finished = playback.finished
        board.close()
        print(json.dumps({"finished": finished, "rows": len(rows["inputs"])}))
        """,
        plant,
        log,
    )
    assert out["finished"] is False
    lines = scan_lines(log)
    stop = next(i for i, line in enumerate(lines) if line.startswith("aoscan-stop"))
    assert lines[stop + 1 : stop + 4] == [
        f"ulAOutScanStop {SERIAL} -> 0",
        f"ulAInScanStop {SERIAL} -> 0",
        f"ulAOutArray {SERIAL} 0 1 BIP10VOLTS,BIP10VOLTS 0 0.000000,0.000000 -> 0",
    ]
    assert int(lines[stop].split()[2]) < 50  # stopped mid-table


def test_a_device_without_an_ao_pacer_refuses_with_its_reason(
    plant: harness.PlantServer, tmp_path: Path
) -> None:
    log = tmp_path / "uldaq.log"
    out = child(
        """
        refusal = board.pacing_refusal(0.01, n)
        try:
            board.start_paced(TABLE, 0.01)
            started = None
        except BoardError as exc:
            started = str(exc)
        board.close()
        print(json.dumps({"refusal": refusal, "start": started}))
        """,
        plant,
        log,
        FAKE_ULDAQ_NO_PACER="ao",
    )
    assert out["refusal"] == "the USB-1608GX-2AO's D/A has no pacer"
    assert out["start"].endswith(
        "cannot pace: the USB-1608GX-2AO's D/A has no pacer; outputs zeroed"
    )
    assert "Scan" not in log.read_text()


def test_discovery_says_whether_each_device_can_pace(
    plant: harness.PlantServer, tmp_path: Path
) -> None:
    code = """
        found = mcc.discover(rig)
        print(json.dumps([entry.cannot_pace for entry in found]))
        """
    assert child(code, plant, tmp_path / "a.log") == [None]
    assert child(code, plant, tmp_path / "b.log", FAKE_ULDAQ_NO_PACER="ai") == [
        "the USB-1608GX-2AO's A/D has no pacer"
    ]
