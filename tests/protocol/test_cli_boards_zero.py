"""`prctl boards` and `prctl zero` as a user runs them, with the fake libuldaq and without any.

"Without" is made certain: LD_LIBRARY_PATH points at a directory holding empty files named
libuldaq.so and libuldaq.so.1, and the dynamic loader stops at the first file of a name
it finds there, so even a libuldaq installed system-wide cannot load.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import pytest

from prctl.boards.serial.discover import NO_BRIDGE, bridge_ports
from prctl.boards.sim.board import NO_SIM_PACER
from tests.doubles.libuldaq import harness

#: the command line against the libuldaq double, process by process
pytestmark = pytest.mark.slow

SERIAL = "01ABCDEF"
INSTALL = "install it with: sudo scripts/install-libuldaq.sh"


def with_fake(*args: str | Path, env: dict[str, str]) -> subprocess.CompletedProcess[str]:
    """`prctl ARGS` in a child that loads the fake libuldaq."""
    code = (
        "import sys\n"
        f"sys.argv = ['prctl', *{[str(a) for a in args]!r}]\n"
        "from prctl.cli.app import main\n"
        "main()\n"
    )
    return harness.run_python(code, env)


@pytest.fixture
def unloadable(tmp_path: Path) -> dict[str, str]:
    """An environment in which `import uldaq` raises OSError, whatever is installed."""
    stubs = tmp_path / "no-libuldaq"
    stubs.mkdir()
    for name in ("libuldaq.so", "libuldaq.so.1"):
        (stubs / name).write_bytes(b"")
    env = {k: v for k, v in os.environ.items() if not k.startswith("FAKE_ULDAQ_")}
    env["LD_LIBRARY_PATH"] = str(stubs)
    return env


def without_libuldaq(env: dict[str, str], *args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "prctl", *args],
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
        stdin=subprocess.DEVNULL,
    )


def entries(stdout: str) -> list[dict[str, Any]]:
    listing: list[dict[str, Any]] = json.loads(stdout)
    return listing


def serial_urls() -> list[str | None]:
    from serial.tools.list_ports import comports

    # USB ports only, or the one line saying there are none
    found: list[str | None] = [
        f"serial://{port.device}" for port in sorted(comports()) if port.vid is not None
    ]
    return found or [None]


def test_import_uldaq_really_fails_in_the_unloadable_environment(
    unloadable: dict[str, str],
) -> None:
    proc = subprocess.run(
        [sys.executable, "-c", "import uldaq"], env=unloadable, capture_output=True, text=True
    )
    assert proc.returncode == 1
    assert "OSError: " in proc.stderr
    assert "libuldaq.so" in proc.stderr


def test_boards_lists_the_simulator_each_mcc_device_and_the_serial_ports() -> None:
    proc = with_fake("boards", "--json", env={"FAKE_ULDAQ_SERIAL": f"{SERIAL},BBB222"})
    listing = entries(harness.assert_ok(proc))
    assert listing[0] == {
        "kind": "sim",
        "url": "sim://",
        "description": "the simulated board: the rig's plant physics, no hardware",
        "problem": None,
        "cannot_pace": NO_SIM_PACER,
    }
    assert listing[1]["url"] == "sim://?pacing=board"
    assert listing[1]["cannot_pace"] is None
    mcc = [e for e in listing if e["kind"] == "uldaq"]
    assert [(e["url"], e["problem"]) for e in mcc] == [
        (f"uldaq://{SERIAL}", None),
        ("uldaq://BBB222", None),
    ]
    assert mcc[0]["description"] == (
        f"USB-1608GX-2AO serial {SERIAL}: 16 A/D (8 differential) 16-bit; 2 D/A BIP10VOLTS 16-bit"
    )
    assert [e["url"] for e in listing if e["kind"] == "serial"] == serial_urls()


def test_boards_says_why_a_device_does_not_fit_the_rig_or_cannot_be_opened() -> None:
    proc = with_fake(
        "boards",
        "--json",
        "--rig",
        "model",
        env={"FAKE_ULDAQ_SERIAL": "NO PERMISSION,AAA111", "FAKE_ULDAQ_AO_RANGES": "UNI5VOLTS"},
    )
    mcc = [e for e in entries(harness.assert_ok(proc)) if e["kind"] == "uldaq"]
    assert [e["url"] for e in mcc] == ["uldaq://?index=0", "uldaq://AAA111"]
    assert mcc[0]["problem"].startswith(
        "no permission to open it: install the udev rule hal/udev/60-prctl.rules"
    )
    assert mcc[1]["problem"].startswith(
        "cannot run rig model: its D/A ranges (UNI5VOLTS) do not hold the rig's -5..+5 V"
    )


def test_boards_in_words_gives_each_url_and_problem() -> None:
    proc = with_fake("boards", env={"FAKE_ULDAQ_AI_CHANNELS": "2"})
    out = harness.assert_ok(proc).splitlines()
    assert out[0].split() == ["sim://", "the", "simulated", "board:", *out[0].split()[4:]]
    assert out[1].split()[:3] == ["pacing:", "host", "only"]
    paced = out.index(next(line for line in out if line.startswith("sim://?pacing=board ")))
    assert out[paced + 1].split()[:4] == ["pacing:", "board", "or", "host"]
    mcc = next(i for i, line in enumerate(out) if line.startswith(f"uldaq://{SERIAL} "))
    assert out[mcc + 1].strip().startswith("! cannot run rig prototype: it has 2 single-ended")


def test_boards_without_libuldaq_says_how_to_install_it_and_exits_0(
    unloadable: dict[str, str],
) -> None:
    proc = without_libuldaq(unloadable, "boards", "--json")
    assert proc.returncode == 0, proc.stderr
    listing = entries(proc.stdout)
    assert listing[0]["url"] == "sim://"
    (mcc,) = [e for e in listing if e["kind"] == "uldaq"]
    assert mcc["url"] is None
    assert mcc["problem"].startswith("libuldaq, MCC's driver library, cannot be loaded (")
    assert INSTALL in mcc["problem"]
    assert [e["url"] for e in listing if e["kind"] == "serial"] == serial_urls()


def test_zero_on_uldaq_without_libuldaq_exits_2_with_one_line(unloadable: dict[str, str]) -> None:
    proc = without_libuldaq(unloadable, "zero", "--board", "uldaq://")
    assert proc.returncode == 2
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("error: libuldaq, MCC's driver library, cannot be loaded (")
    assert lines[0].endswith(f"{INSTALL} (see hal/README.md)")


def test_zero_writes_0v_to_every_output_of_the_device(tmp_path: Path) -> None:
    log = tmp_path / "uldaq.log"
    proc = with_fake(
        "zero",
        "--board",
        "uldaq://",
        env={"FAKE_ULDAQ_AO_CHANNELS": "4", "FAKE_ULDAQ_LOG": str(log)},
    )
    assert harness.assert_ok(proc).startswith("uldaq://: every D/A output at 0 V (uldaq: ")
    zeros = (
        f"ulAOutArray {SERIAL} 0 3 BIP10VOLTS,BIP10VOLTS,BIP10VOLTS,BIP10VOLTS 0 "
        "0.000000,0.000000,0.000000,0.000000 -> 0"
    )
    calls = log.read_text().splitlines()
    assert calls[0] == f"ulConnectDaqDevice {SERIAL} -> 0"
    assert set(calls[1:-2]) == {zeros}
    assert calls[-2:] == [
        f"ulDisconnectDaqDevice {SERIAL} -> 0",
        f"ulReleaseDaqDevice {SERIAL} -> 0",
    ]


def test_zero_with_a_rig_uses_the_rigs_board(tmp_path: Path) -> None:
    from prctl.config_files import shipped_dir

    rig = tmp_path / "bench.toml"
    text = (shipped_dir() / "prototype.toml").read_text()
    rig.write_text(text.replace('board = "sim://"', 'board = "uldaq://?serial=BBB222"', 1))
    assert rig.read_text() != text
    log = tmp_path / "uldaq.log"
    proc = with_fake(
        "zero",
        "--rig",
        rig,
        env={"FAKE_ULDAQ_SERIAL": "AAA111,BBB222", "FAKE_ULDAQ_LOG": str(log)},
    )
    assert harness.assert_ok(proc).startswith("uldaq://?serial=BBB222: every D/A output at 0 V")
    assert {line.split()[1] for line in log.read_text().splitlines()} == {"BBB222"}


@pytest.mark.parametrize(
    ("fail", "code", "says"),
    [
        ("ulConnectDaqDevice:1:USB_DEV_NO_PERMISSION", 2, "60-prctl.rules"),
        ("ulAOutArray:2:DEAD_DEV", 1, "zeroing the D/A outputs: Device no longer responding"),
    ],
)
def test_zero_that_fails_says_why_in_one_line(fail: str, code: int, says: str) -> None:
    proc = with_fake("zero", "--board", "uldaq://", env={"FAKE_ULDAQ_FAIL": fail})
    assert proc.returncode == code
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("error: uldaq:// (USB-1608GX-2AO serial 01ABCDEF): ")
    assert says in lines[0]


def test_zero_alone_zeroes_the_prototype_rigs_board() -> None:
    proc = with_fake("zero", env={})
    out = harness.assert_ok(proc)
    assert out.startswith("sim://: every D/A output at 0 V (sim: simulated PR rig (prototype)")


def test_only_usb_serial_ports_are_listed_as_bridges() -> None:
    def port(device: str, vid: int | None, description: str, hwid: str) -> SimpleNamespace:
        return SimpleNamespace(device=device, vid=vid, description=description, hwid=hwid)

    ports = [
        port("/dev/ttyS0", None, "n/a", "n/a"),
        port("/dev/ttyUSB0", 0x0403, "FT232R USB UART", "USB VID:PID=0403:6001"),
        port("/dev/ttyACM0", 0x2341, "Arduino Uno", "USB VID:PID=2341:0043"),
    ]
    assert [(s.url, s.description) for s in bridge_ports(ports)] == [
        ("serial:///dev/ttyACM0", "Arduino Uno [USB VID:PID=2341:0043]"),
        ("serial:///dev/ttyUSB0", "FT232R USB UART [USB VID:PID=0403:6001]"),
    ]
    none = bridge_ports(ports[:1])
    assert [(s.url, s.description) for s in none] == [(None, NO_BRIDGE)]
