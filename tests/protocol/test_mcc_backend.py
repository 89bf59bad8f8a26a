"""The uldaq backend (prctl.boards.mcc.board) on the fake libuldaq: the exact calls it makes.

Each scenario runs in a child (see tests/doubles/libuldaq/harness.py) that opens a
board, drives it, prints what happened as JSON; the test compares that and the fake's
log of every call.
"""

from __future__ import annotations

import json
import pickle
import re
import tempfile
import textwrap
from pathlib import Path
from typing import Any

import pytest

from prctl.config import load_rig
from prctl.config_files import shipped_dir
from tests.doubles.libuldaq import harness

SERIAL = "01ABCDEF"


def ain(channel: int, result: str, mode: str = "SINGLE_ENDED") -> str:
    """The fake's log line of one ulAIn at BIP5VOLTS: result is `0 VOLTS` or an error code."""
    return f"ulAIn {SERIAL} {channel} {mode} BIP5VOLTS 0 -> {result}"


def aout(values: list[float], result: int = 0, low: int = 0) -> str:
    """The log line of one ulAOutArray at BIP10VOLTS from D/A `low` on."""
    ranges = ",".join(["BIP10VOLTS"] * len(values))
    volts = ",".join(f"{v:.6f}" for v in values)
    return f"ulAOutArray {SERIAL} {low} {low + len(values) - 1} {ranges} 0 {volts} -> {result}"


ZEROS = aout([0.0, 0.0])
RELEASE = [f"ulDisconnectDaqDevice {SERIAL} -> 0", f"ulReleaseDaqDevice {SERIAL} -> 0"]

# The child unpickles the rig the parent loaded: building pint's registry for each child
# would cost most of its start-up.
PRELUDE = """\
import json, pickle, sys
from prctl.boards import open_board
from prctl.clock import MonotonicClock
from prctl.errors import PrctlError

with open(sys.argv[1], "rb") as fh:
    rig = pickle.load(fh)

def attempt(call, *args):
    \"\"\"[error type, message, exit code] if call(*args) raises a PrctlError, else its value.\"\"\"
    try:
        return call(*args)
    except PrctlError as exc:
        return [type(exc).__name__, str(exc), exc.exit_code]

def board(url="uldaq://"):
    return open_board(url, rig, MonotonicClock())
"""


def run(code: str, env: dict[str, str], rig: str | Path = "prototype") -> Any:
    """PRELUDE + code in a child against the fake, on `rig`; the JSON it printed last."""
    with tempfile.NamedTemporaryFile(suffix=".pickle", delete=False) as fh:
        pickle.dump(load_rig(str(rig)), fh)
    try:
        body = f"import sys; sys.argv[1:] = [{fh.name!r}]\n" + PRELUDE + textwrap.dedent(code)
        stdout = harness.assert_ok(harness.run_python(body, env))
    finally:
        Path(fh.name).unlink()
    return json.loads(stdout.splitlines()[-1])


@pytest.fixture
def log(tmp_path: Path) -> Path:
    return tmp_path / "uldaq.log"


def lines(log: Path) -> list[str]:
    return log.read_text().splitlines() if log.exists() else []


def rig_file(tmp_path: Path, **replace: str) -> Path:
    """The shipped prototype rig with some lines replaced, e.g. ai='ai = [4, 5, 6, 7]'."""
    text = (shipped_dir() / "prototype.toml").read_text()
    for key, line in replace.items():
        text, count = re.subn(rf"^{key} = .*$", line, text, count=1, flags=re.M)
        assert count == 1, key
    path = tmp_path / "rig.toml"
    path.write_text(text)
    return path


def test_reads_the_rigs_channels_at_5v_and_writes_both_outputs_in_one_call(log: Path) -> None:
    facts = run(
        """
        with board() as b:
            facts = {"info": b.info.describe(), "reads": [b.read_inputs(), b.read_inputs()]}
            b.write_outputs(1.5, -0.75)
            b.write_outputs(7.0, -9.0)
        print(json.dumps(facts))
        """,
        # channel 2 reads beyond +5 V: the converter saturates at the range's limit
        {"FAKE_ULDAQ_AI": "1.25,-2.5,6.0,4.75", "FAKE_ULDAQ_LOG": str(log)},
    )
    assert facts["info"] == (
        f"uldaq: USB-1608GX-2AO (serial {SERIAL}), 4 A/D -5..+5 V 16-bit, 2 D/A -5..+5 V 16-bit"
    )
    assert facts["reads"] == [[1.25, -2.5, 5.0, 4.75]] * 2
    reads = [
        ain(0, "0 1.250000"),
        ain(1, "0 -2.500000"),
        ain(2, "0 5.000000"),
        ain(3, "0 4.750000"),
    ]
    assert lines(log) == [
        f"ulConnectDaqDevice {SERIAL} -> 0",
        ZEROS,  # at open
        *reads,
        *reads,
        aout([1.5, -0.75]),
        # clamped to the rig's +-5 V, not refused by the library's +-10 V range
        aout([5.0, -5.0]),
        ZEROS,  # close
        *RELEASE,
    ]


def test_channels_input_mode_and_output_order_come_from_the_rig(tmp_path: Path, log: Path) -> None:
    rig = rig_file(
        tmp_path,
        input_mode='input_mode = "differential"',
        ai="ai = [7, 5, 6, 4]",
        ao="ao = [2, 0]",
    )
    reads = run(
        """
        with board() as b:
            reads = b.read_inputs()
            b.write_outputs(1.5, -0.75)
        print(json.dumps(reads))
        """,
        {
            "FAKE_ULDAQ_AI": "0,0,0,0,0.4,0.5,0.6,0.7",
            "FAKE_ULDAQ_AO_CHANNELS": "4",
            "FAKE_ULDAQ_LOG": str(log),
        },
        rig=rig,
    )
    assert reads == [0.7, 0.5, 0.6, 0.4]
    zeros4 = aout([0.0] * 4)
    assert lines(log) == [
        f"ulConnectDaqDevice {SERIAL} -> 0",
        zeros4,
        ain(7, "0 0.700000", "DIFFERENTIAL"),
        ain(5, "0 0.500000", "DIFFERENTIAL"),
        ain(6, "0 0.600000", "DIFFERENTIAL"),
        ain(4, "0 0.400000", "DIFFERENTIAL"),
        # theta on D/A 2, xoa on D/A 0, and D/A 1 between them held at 0 V
        aout([-0.75, 0.0, 1.5]),
        zeros4,  # close zeroes every D/A channel of the device
        *RELEASE,
    ]


READ_THEN_CLOSE = """
b = board()
b.write_outputs(1.0, -1.0)
failed = attempt(b.read_inputs)
closed = attempt(b.close)
print(json.dumps([failed, closed]))
"""
WRITE_THEN_CLOSE = READ_THEN_CLOSE.replace(
    "attempt(b.read_inputs)", "attempt(b.write_outputs, 2.0, -2.0)"
)
WROTE = aout([1.0, -1.0])


@pytest.mark.parametrize(
    ("fail", "code", "failing_line", "kind", "says"),
    [
        # the 3rd A/D call: channel 2 of the first read
        ("ulAIn:3:DEAD_DEV:once", READ_THEN_CLOSE, ain(2, "8"),
         "BoardTimeoutError", r"reading A/D channel 2: Device no longer responding \(DEAD_DEV\); "
         r"the board stopped answering \(a USB timeout\)"),
        ("ulAIn:1:TIMEDOUT:once", READ_THEN_CLOSE, ain(0, "20"),
         "BoardTimeoutError", r"timed out \(TIMEDOUT\); the board did not answer in time"),
        ("ulAIn:2:DEV_NOT_CONNECTED:once", READ_THEN_CLOSE, ain(1, "7"),
         "BoardError", r"\(DEV_NOT_CONNECTED\); check the USB cable and the board's power"),
        ("ulAIn:4:BAD_AI_CHAN:once", READ_THEN_CLOSE, ain(3, "14"),
         "BoardError", r"channel 3: Invalid analog input .*\(BAD_AI_CHAN\); outputs zeroed$"),
        # the 1st D/A call zeroes at open, the 2nd writes 1, -1: the 3rd is the failing write
        ("ulAOutArray:3:DEAD_DEV:once", WRITE_THEN_CLOSE, aout([2.0, -2.0], 8),
         "BoardTimeoutError", r"writing the D/A outputs: Device no longer responding \(DEAD_DEV\)"),
        ("ulAOutArray:3:DEV_NOT_CONNECTED:once", WRITE_THEN_CLOSE, aout([2.0, -2.0], 7),
         "BoardError", r"writing the D/A outputs: .*\(DEV_NOT_CONNECTED\); check the USB cable"),
    ],
)  # fmt: skip
def test_a_failed_call_zeroes_the_outputs_then_raises_its_kind(
    log: Path, fail: str, code: str, failing_line: str, kind: str, says: str
) -> None:
    failed, closed = run(code, {"FAKE_ULDAQ_FAIL": fail, "FAKE_ULDAQ_LOG": str(log)})
    error_type, message, exit_code = failed
    assert error_type == kind
    assert exit_code == 1  # a board fault aborts the move
    assert message.startswith(f"uldaq:// (USB-1608GX-2AO serial {SERIAL}): ")
    assert re.search(says, message), message
    assert message.endswith("; outputs zeroed")
    assert closed is None
    calls = lines(log)
    at = calls.index(failing_line)
    assert WROTE in calls[:at]
    assert calls[at + 1] == ZEROS  # zeroed before the error was raised
    assert calls[at + 2 :] == [ZEROS, *RELEASE]  # close zeroes, then frees the device


def test_when_zeroing_fails_too_the_error_says_so_and_close_still_frees_the_device(
    log: Path,
) -> None:
    failed, closed = run(
        WRITE_THEN_CLOSE, {"FAKE_ULDAQ_FAIL": "ulAOutArray:3:DEAD_DEV", "FAKE_ULDAQ_LOG": str(log)}
    )
    assert failed[0] == "BoardTimeoutError"
    assert failed[1].endswith("; zeroing the outputs failed too (DEAD_DEV)")
    assert closed[0] == "BoardTimeoutError"
    assert "zeroing the D/A outputs: Device no longer responding (DEAD_DEV)" in closed[1]
    dead = [line for line in lines(log) if line.startswith("ulAOutArray") and line.endswith("-> 8")]
    assert len(dead) == 3  # the write, the zero after it, the zero of close
    assert lines(log)[-2:] == RELEASE


def refused_at_open(log: Path, env: dict[str, str]) -> str:
    """The message of the BoardOpenError (exit 2) that opening uldaq:// raises."""
    error_type, message, exit_code = run(
        "print(json.dumps(attempt(board)))", {**env, "FAKE_ULDAQ_LOG": str(log)}
    )
    assert (error_type, exit_code) == ("BoardOpenError", 2)
    return str(message)


@pytest.mark.parametrize(
    ("env", "says"),
    [
        ({"FAKE_ULDAQ_AI_RANGES": "BIP10VOLTS,BIP2VOLTS"},
         r"cannot run rig prototype: its A/D has no -5\.\.\+5 V range in single-ended mode "
         r"\(daq\.ai_range; it offers BIP10VOLTS, BIP2VOLTS\)"),
        ({"FAKE_ULDAQ_AO_RANGES": "UNI5VOLTS"},
         r"its D/A ranges \(UNI5VOLTS\) do not hold the rig's -5\.\.\+5 V \(daq\.ao_range\), so "
         r"it cannot drive the bipolar amplifier; boards that fit: USB-1208HS-2AO"),
        ({"FAKE_ULDAQ_AI_CHANNELS": "3"},
         r"it has 3 single-ended A/D channels and the rig reads channels \[0, 1, 2, 3\]"),
        ({"FAKE_ULDAQ_AO_CHANNELS": "1"},
         r"it has 1 D/A channels and the rig writes channels \[0, 1\] \(daq\.channels\.ao\)"),
        ({"FAKE_ULDAQ_AO_CHANNELS": "0", "FAKE_ULDAQ_AI_CHANNELS": "0"},
         r"it has 0 single-ended A/D channels .*; it has 0 D/A channels"),
    ],
)  # fmt: skip
def test_a_device_lacking_a_channel_or_range_is_refused_before_connecting(
    log: Path, env: dict[str, str], says: str
) -> None:
    message = refused_at_open(log, env)
    assert message.startswith(f"uldaq:// (USB-1608GX-2AO serial {SERIAL}) cannot run rig ")
    assert re.search(says, message), message
    assert lines(log) == [f"ulReleaseDaqDevice {SERIAL} -> 0"]  # never connected


@pytest.mark.parametrize(
    ("env", "says"),
    [
        ({"FAKE_ULDAQ_FAIL": "ulConnectDaqDevice:1:USB_DEV_NO_PERMISSION"},
         r"connecting: Insufficient permission to access this device \(USB_DEV_NO_PERMISSION\); "
         r"install the udev rule hal/udev/60-prctl.rules .* add yourself to group prctl"),
        ({"FAKE_ULDAQ_FAIL": "ulConnectDaqDevice:1:USB_INTERFACE_CLAIMED"},
         r"\(USB_INTERFACE_CLAIMED\); another program holds the board"),
        ({"FAKE_ULDAQ_FAIL": "ulConnectDaqDevice:1:DEV_NOT_CONNECTED"},
         r"connecting: .*\(DEV_NOT_CONNECTED\); check the USB cable"),
        ({"FAKE_ULDAQ_FAIL": "ulAOutArray:1:DEAD_DEV"},
         r"zeroing the D/A outputs: Device no longer responding \(DEAD_DEV\)"),
    ],
)  # fmt: skip
def test_a_failure_while_opening_is_a_board_open_error_and_frees_the_device(
    log: Path, env: dict[str, str], says: str
) -> None:
    message = refused_at_open(log, env)
    assert re.search(says, message), message
    calls = lines(log)
    # nothing read, nothing but 0 V written (the zero at open is the last step of opening)
    zero_only = re.compile(r"ulAOutArray \S+ 0 1 \S+ 0 0\.000000,0\.000000 -> \d+")
    io = [c for c in calls if c.startswith(("ulAIn", "ulAOut"))]
    assert all(zero_only.fullmatch(c) for c in io), io
    assert calls[-1] == f"ulReleaseDaqDevice {SERIAL} -> 0"


@pytest.mark.parametrize(
    ("url", "devices", "opened_or_says"),
    [
        ("uldaq://BBB222", "AAA111,BBB222,CCC333", "BBB222"),
        ("uldaq://?serial=CCC333", "AAA111,BBB222,CCC333", "CCC333"),
        ("uldaq://?index=1", "AAA111,BBB222,CCC333", "BBB222"),
        ("uldaq://USB-1608GX-2AO?index=2", "AAA111,BBB222,CCC333", "CCC333"),
        ("uldaq://", "AAA111,BBB222",
         r"uldaq://: 2 MCC devices match; name one: USB-1608GX-2AO serial AAA111 "
         r"\(uldaq://AAA111\); USB-1608GX-2AO serial BBB222 \(uldaq://BBB222\)$"),
        ("uldaq://DDD444", "AAA111", r"no MCC device matches; found: USB-1608GX-2AO serial AAA111"),
        ("uldaq://", "", r"^uldaq://: no MCC device found; plug it in"),
        ("uldaq://", "NO PERMISSION",
         r"Insufficient permission .*\(USB_DEV_NO_PERMISSION\); install the udev rule"),
    ],
)  # fmt: skip
def test_the_url_picks_one_device_or_says_what_is_there(
    log: Path, url: str, devices: str, opened_or_says: str
) -> None:
    env = {"FAKE_ULDAQ_SERIAL": devices, "FAKE_ULDAQ_LOG": str(log)}
    if not devices:
        env["FAKE_ULDAQ_DEVICES"] = "0"
    if devices == "NO PERMISSION":  # what the real library does without the udev rule
        env["FAKE_ULDAQ_FAIL"] = "ulConnectDaqDevice:1:USB_DEV_NO_PERMISSION"
    outcome = run(
        f"""
        b = attempt(board, {url!r})
        print(json.dumps(b.info.serial if hasattr(b, "info") else b))
        if hasattr(b, "info"):
            b.close()
        """,
        env,
    )
    if isinstance(outcome, str):
        assert outcome == opened_or_says
        assert lines(log)[0] == f"ulConnectDaqDevice {opened_or_says} -> 0"
        return
    assert outcome[0] == "BoardOpenError"
    assert re.search(opened_or_says, outcome[1]), outcome[1]
    assert not [c for c in lines(log) if c.startswith("ulConnect") and c.endswith("-> 0")]
