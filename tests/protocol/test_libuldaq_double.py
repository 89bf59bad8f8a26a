"""The fake libuldaq (tests/doubles/libuldaq) driven through the real ``uldaq`` package.

Each scenario runs in a child interpreter (see ``harness``): ``uldaq`` binds
libuldaq at import and the fake reads its FAKE_ULDAQ_* settings on first use.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
import textwrap
from pathlib import Path
from typing import Any

import pytest

from tests.doubles.libuldaq import harness

SERIAL = "01ABCDEF"

# Shared by every child: the imports and two small helpers.
PRELUDE = """\
import json
from uldaq import (
    AInFlag, AiInputMode, AOutFlag, AOutListFlag, DaqDevice, DaqDeviceDescriptor,
    InterfaceType, Range, ULError, ULException, get_daq_device_inventory,
)

def open_first():
    device = DaqDevice(get_daq_device_inventory(InterfaceType.USB)[0])
    device.connect()
    return device

def error_of(call, *args):
    \"\"\"None if call(*args) succeeds, else [ULError name, code, message].\"\"\"
    try:
        call(*args)
    except ULException as exc:
        assert isinstance(exc.error_code, ULError)
        return [exc.error_code.name, int(exc.error_code), exc.error_message]
    return None
"""


def run(code: str, env: dict[str, str]) -> Any:
    """Run PRELUDE + code in a child and return the JSON it printed last."""
    stdout = harness.assert_ok(harness.run_python(PRELUDE + textwrap.dedent(code), env))
    return json.loads(stdout.splitlines()[-1])


def log_lines(log: Path) -> list[str]:
    return log.read_text().splitlines()


@pytest.fixture(scope="module", autouse=True)
def lib_dir() -> Path:
    # Builds for real: without cc this fails, it does not skip.
    return harness.build()


@pytest.fixture
def log(tmp_path: Path) -> Path:
    return tmp_path / "uldaq.log"


def test_exports_exactly_the_functions_the_wrapper_uses(lib_dir: Path) -> None:
    proc = subprocess.run(
        ["make", "-C", str(lib_dir), "check", f"PYTHON={sys.executable}"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    found = re.search(r"exports all (\d+) ul\* functions", proc.stdout)
    assert found is not None, proc.stdout
    assert int(found.group(1)) > 100


def test_inventory_info_reads_and_writes_with_the_exchange_logged(log: Path) -> None:
    facts = run(
        """
        descriptors = get_daq_device_inventory(InterfaceType.USB)
        device = DaqDevice(descriptors[0])
        ai, ao = device.get_ai_device(), device.get_ao_device()
        ai_info, ao_info = ai.get_info(), ao.get_info()
        facts = {
            "inventory": [
                [d.product_name, d.product_id, d.unique_id, d.dev_string, d.dev_interface.name]
                for d in descriptors
            ],
            "ai_chans": ai_info.get_num_chans(),
            "ai_diff_chans": ai_info.get_num_chans_by_mode(AiInputMode.DIFFERENTIAL),
            "ai_se_ranges": [r.name for r in ai_info.get_ranges(AiInputMode.SINGLE_ENDED)],
            "ai_diff_ranges": [r.name for r in ai_info.get_ranges(AiInputMode.DIFFERENTIAL)],
            "ai_resolution": ai_info.get_resolution(),
            "ao_chans": ao_info.get_num_chans(),
            "ao_ranges": [r.name for r in ao_info.get_ranges()],
            "ao_resolution": ao_info.get_resolution(),
            "has_dio": device.get_dio_device() is not None,
            "connected_before": device.is_connected(),
        }
        device.connect()
        facts["connected"] = device.is_connected()
        facts["volts"] = [
            ai.a_in(ch, AiInputMode.SINGLE_ENDED, Range.BIP10VOLTS, AInFlag.DEFAULT)
            for ch in range(4)
        ]
        # -2.5 V on a +-2 V range: the converter saturates
        facts["diff"] = ai.a_in(1, AiInputMode.DIFFERENTIAL, Range.BIP2VOLTS, AInFlag.DEFAULT)
        ao.a_out_list(
            0, 1, [Range.BIP10VOLTS, Range.BIP10VOLTS], AOutListFlag.DEFAULT, [1.25, -0.5]
        )
        ao.a_out(1, Range.BIP10VOLTS, AOutFlag.DEFAULT, 10.0)
        device.disconnect()
        facts["connected_after"] = device.is_connected()
        device.release()
        print(json.dumps(facts))
        """,
        {"FAKE_ULDAQ_AI": "1.25, -2.5, , 3.75", "FAKE_ULDAQ_LOG": str(log)},
    )
    assert facts == {
        "inventory": [["USB-1608GX-2AO", 0x112, SERIAL, "USB-1608GX-2AO", "USB"]],
        "ai_chans": 16,
        "ai_diff_chans": 8,
        "ai_se_ranges": ["BIP10VOLTS", "BIP5VOLTS", "BIP2VOLTS", "BIP1VOLTS"],
        "ai_diff_ranges": ["BIP10VOLTS", "BIP5VOLTS", "BIP2VOLTS", "BIP1VOLTS"],
        "ai_resolution": 16,
        "ao_chans": 2,
        "ao_ranges": ["BIP10VOLTS"],
        "ao_resolution": 16,
        "has_dio": False,
        "connected_before": False,
        "connected": True,
        "volts": [1.25, -2.5, 0.0, 3.75],
        "diff": -2.0,
        "connected_after": False,
    }
    assert log_lines(log) == [
        f"ulConnectDaqDevice {SERIAL} -> 0",
        f"ulAIn {SERIAL} 0 SINGLE_ENDED BIP10VOLTS 0 -> 0 1.250000",
        f"ulAIn {SERIAL} 1 SINGLE_ENDED BIP10VOLTS 0 -> 0 -2.500000",
        f"ulAIn {SERIAL} 2 SINGLE_ENDED BIP10VOLTS 0 -> 0 0.000000",
        f"ulAIn {SERIAL} 3 SINGLE_ENDED BIP10VOLTS 0 -> 0 3.750000",
        f"ulAIn {SERIAL} 1 DIFFERENTIAL BIP2VOLTS 0 -> 0 -2.000000",
        f"ulAOutArray {SERIAL} 0 1 BIP10VOLTS,BIP10VOLTS 0 1.250000,-0.500000 -> 0",
        f"ulAOut {SERIAL} 1 BIP10VOLTS 0 10.000000 -> 0",
        f"ulDisconnectDaqDevice {SERIAL} -> 0",
        f"ulReleaseDaqDevice {SERIAL} -> 0",
    ]


def test_ai_file_scripts_a_sequence_per_channel(tmp_path: Path) -> None:
    script = tmp_path / "ai.csv"
    script.write_text("# ch0, ch1\n1.0, 2.0\n\n1.5\n, 2.5\n")
    reads = run(
        """
        device = open_first()
        ai = device.get_ai_device()
        def read(ch, rng=Range.BIP10VOLTS):
            return ai.a_in(ch, AiInputMode.SINGLE_ENDED, rng, AInFlag.DEFAULT)
        reads = [read(0), read(1)]
        # a refused read consumes no row
        reads.append(error_of(read, 0, Range.BIP20VOLTS)[0])
        reads += [read(0), read(0), read(1), read(1), read(0), read(1)]
        device.disconnect()
        device.release()
        print(json.dumps(reads))
        """,
        {"FAKE_ULDAQ_AI_FILE": str(script), "FAKE_ULDAQ_AI": "9,8"},
    )
    # Row k serves the k-th read of each channel; a missing value falls back to
    # FAKE_ULDAQ_AI, and the last row holds once the file is used up.
    assert reads == [1.0, 2.0, "BAD_RANGE", 1.5, 9.0, 8.0, 2.5, 9.0, 2.5]


@pytest.mark.parametrize(
    ("spec", "third"),
    [
        ("ulAIn:2:DEAD_DEV", ["DEAD_DEV", 8, "Device no longer responding"]),
        ("ulAIn:2:DEAD_DEV:once", 0.5),
    ],
)
def test_injected_dead_dev_on_a_in_raises_ulexception(spec: str, third: Any, log: Path) -> None:
    outcomes = run(
        """
        device = open_first()
        ai = device.get_ai_device()
        outcomes = []
        for _ in range(3):
            try:
                outcomes.append(
                    ai.a_in(0, AiInputMode.SINGLE_ENDED, Range.BIP10VOLTS, AInFlag.DEFAULT)
                )
            except ULException as exc:
                assert exc.error_code is ULError.DEAD_DEV
                outcomes.append([exc.error_code.name, int(exc.error_code), exc.error_message])
        device.disconnect()
        device.release()
        print(json.dumps(outcomes))
        """,
        {"FAKE_ULDAQ_AI": "0.5", "FAKE_ULDAQ_FAIL": spec, "FAKE_ULDAQ_LOG": str(log)},
    )
    assert outcomes == [0.5, ["DEAD_DEV", 8, "Device no longer responding"], third]
    ain = [line for line in log_lines(log) if line.startswith("ulAIn ")]
    assert ain[1] == f"ulAIn {SERIAL} 0 SINGLE_ENDED BIP10VOLTS 0 -> 8"
    assert ain[2].endswith("-> 8" if isinstance(third, list) else "-> 0 0.500000")


def test_injected_errors_by_name_or_number_on_connect_and_a_out_list(log: Path) -> None:
    outcomes = run(
        """
        device = DaqDevice(get_daq_device_inventory(InterfaceType.USB)[0])
        ao = device.get_ao_device()
        outcomes = [error_of(device.connect), error_of(device.connect)]
        outcomes.append(
            error_of(ao.a_out_list, 0, 0, [Range.BIP10VOLTS], AOutListFlag.DEFAULT, [1.0])
        )
        device.disconnect()
        device.release()
        print(json.dumps(outcomes))
        """,
        {
            "FAKE_ULDAQ_FAIL": "ulConnectDaqDevice:1:USB_DEV_NO_PERMISSION:once, ulAOutArray:1:7",
            "FAKE_ULDAQ_LOG": str(log),
        },
    )
    assert outcomes == [
        ["USB_DEV_NO_PERMISSION", 4, "Insufficient permission to access this device"],
        None,
        ["DEV_NOT_CONNECTED", 7, "Device not connected or connection lost"],
    ]
    assert log_lines(log)[:3] == [
        f"ulConnectDaqDevice {SERIAL} -> 4",
        f"ulConnectDaqDevice {SERIAL} -> 0",
        f"ulAOutArray {SERIAL} 0 0 BIP10VOLTS 0 1.000000 -> 7",
    ]


def test_out_of_range_outputs_are_refused_with_bad_da_val_never_clamped(log: Path) -> None:
    outcomes = run(
        """
        device = open_first()
        ao = device.get_ao_device()
        bip10 = [Range.BIP10VOLTS, Range.BIP10VOLTS]
        outcomes = [
            error_of(ao.a_out, 0, Range.BIP10VOLTS, AOutFlag.DEFAULT, 10.5),
            error_of(ao.a_out, 1, Range.BIP10VOLTS, AOutFlag.DEFAULT, -10.5),
            error_of(ao.a_out_list, 0, 1, bip10, AOutListFlag.DEFAULT, [1.0, 10.5]),
            error_of(ao.a_out, 0, Range.BIP10VOLTS, AOutFlag.DEFAULT, float("nan")),
            error_of(ao.a_out, 0, Range.BIP10VOLTS, AOutFlag.NOSCALEDATA, 65536),
            error_of(ao.a_out, 0, Range.BIP5VOLTS, AOutFlag.DEFAULT, 1.0),
            error_of(ao.a_out, 2, Range.BIP10VOLTS, AOutFlag.DEFAULT, 1.0),
            error_of(ao.a_out_list, 0, 1, bip10, AOutListFlag.DEFAULT, [10.0, -10.0]),
        ]
        device.disconnect()
        device.release()
        print(json.dumps(outcomes))
        """,
        {"FAKE_ULDAQ_LOG": str(log)},
    )
    bad_da_val = ["BAD_DA_VAL", 56, "Invalid D/A output value specified"]
    assert outcomes == [
        bad_da_val,
        bad_da_val,
        bad_da_val,
        bad_da_val,
        bad_da_val,
        ["BAD_RANGE", 13, "Invalid range"],
        ["BAD_AO_CHAN", 55, "Invalid analog output channel specified"],
        None,  # the limits themselves are valid
    ]
    assert log_lines(log)[1:-2] == [
        f"ulAOut {SERIAL} 0 BIP10VOLTS 0 10.500000 -> 56",
        f"ulAOut {SERIAL} 1 BIP10VOLTS 0 -10.500000 -> 56",
        f"ulAOutArray {SERIAL} 0 1 BIP10VOLTS,BIP10VOLTS 0 1.000000,10.500000 -> 56",
        f"ulAOut {SERIAL} 0 BIP10VOLTS 0 nan -> 56",
        f"ulAOut {SERIAL} 0 BIP10VOLTS 1 65536.000000 -> 56",
        f"ulAOut {SERIAL} 0 BIP5VOLTS 0 1.000000 -> 13",
        f"ulAOut {SERIAL} 2 BIP10VOLTS 0 1.000000 -> 55",
        f"ulAOutArray {SERIAL} 0 1 BIP10VOLTS,BIP10VOLTS 0 10.000000,-10.000000 -> 0",
    ]


def test_device_lacking_bip5_input() -> None:
    facts = run(
        """
        device = open_first()
        ai = device.get_ai_device()
        info = ai.get_info()
        se = AiInputMode.SINGLE_ENDED
        facts = {
            "se": [r.name for r in info.get_ranges(se)],
            "diff": [r.name for r in info.get_ranges(AiInputMode.DIFFERENTIAL)],
            "bip5": error_of(ai.a_in, 0, se, Range.BIP5VOLTS, AInFlag.DEFAULT),
            "bip10": ai.a_in(0, se, Range.BIP10VOLTS, AInFlag.DEFAULT),
        }
        device.disconnect()
        device.release()
        print(json.dumps(facts))
        """,
        {"FAKE_ULDAQ_AI_RANGES": "BIP10VOLTS,BIP2VOLTS,BIP1VOLTS", "FAKE_ULDAQ_AI": "4.5"},
    )
    assert facts == {
        "se": ["BIP10VOLTS", "BIP2VOLTS", "BIP1VOLTS"],
        "diff": ["BIP10VOLTS", "BIP2VOLTS", "BIP1VOLTS"],
        "bip5": ["BAD_RANGE", 13, "Invalid range"],
        "bip10": 4.5,
    }


def test_device_lacking_bip10_output_or_any_output() -> None:
    facts = run(
        """
        device = open_first()
        ao = device.get_ao_device()
        facts = {
            "ranges": [r.name for r in ao.get_info().get_ranges()],
            "bip10": error_of(ao.a_out, 0, Range.BIP10VOLTS, AOutFlag.DEFAULT, 1.0),
            "uni5": error_of(ao.a_out, 0, Range.UNI5VOLTS, AOutFlag.DEFAULT, 5.0),
            "below_zero": error_of(ao.a_out, 0, Range.UNI5VOLTS, AOutFlag.DEFAULT, -0.1),
        }
        device.disconnect()
        device.release()
        print(json.dumps(facts))
        """,
        {"FAKE_ULDAQ_AO_RANGES": "UNI5VOLTS"},
    )
    assert facts == {
        "ranges": ["UNI5VOLTS"],
        "bip10": ["BAD_RANGE", 13, "Invalid range"],
        "uni5": None,
        "below_zero": ["BAD_DA_VAL", 56, "Invalid D/A output value specified"],
    }
    no_ao = run(
        """
        device = DaqDevice(get_daq_device_inventory(InterfaceType.USB)[0])
        print(json.dumps([device.get_ao_device() is None, device.get_ai_device() is None]))
        device.release()
        """,
        {"FAKE_ULDAQ_AO_CHANNELS": "0"},
    )
    assert no_ao == [True, False]


def test_several_devices_and_a_failure_aimed_at_one(log: Path) -> None:
    facts = run(
        """
        devices = [DaqDevice(d) for d in get_daq_device_inventory(InterfaceType.ANY)]
        facts = {"serials": [d.get_descriptor().unique_id for d in devices], "reads": []}
        for device in devices:
            device.connect()
            ai = device.get_ai_device()
            facts["reads"].append(
                error_of(ai.a_in, 0, AiInputMode.SINGLE_ENDED, Range.BIP1VOLTS, AInFlag.DEFAULT)
            )
            device.disconnect()
            device.release()
        facts["ethernet_only"] = len(get_daq_device_inventory(InterfaceType.ETHERNET))
        print(json.dumps(facts))
        """,
        {
            "FAKE_ULDAQ_SERIAL": "AAA111,BBB222",
            "FAKE_ULDAQ_DEVICES": "3",
            "FAKE_ULDAQ_FAIL": "ulAIn@BBB222:1:DEAD_DEV",
            "FAKE_ULDAQ_LOG": str(log),
        },
    )
    assert facts == {
        "serials": ["AAA111", "BBB222", "01ABCDF1"],
        "reads": [None, ["DEAD_DEV", 8, "Device no longer responding"], None],
        "ethernet_only": 0,
    }
    assert [line for line in log_lines(log) if line.startswith("ulAIn")] == [
        "ulAIn AAA111 0 SINGLE_ENDED BIP1VOLTS 0 -> 0 0.000000",
        "ulAIn BBB222 0 SINGLE_ENDED BIP1VOLTS 0 -> 8",
        "ulAIn 01ABCDF1 0 SINGLE_ENDED BIP1VOLTS 0 -> 0 0.000000",
    ]


def test_unplugged_or_unknown_devices_and_calls_out_of_order(log: Path) -> None:
    facts = run(
        """
        facts = {"inventory": get_daq_device_inventory(InterfaceType.USB)}
        descriptor = DaqDeviceDescriptor()
        descriptor.product_id = 0x112
        descriptor.unique_id = "01ABCDEF"
        descriptor.dev_interface = InterfaceType.USB  # connect() fails on 0 otherwise
        device = DaqDevice(descriptor)  # creating works, as with the real library
        facts["connect"] = error_of(device.connect)
        device.release()
        descriptor.product_id = 0x999
        facts["unknown_product"] = error_of(DaqDevice, descriptor)
        print(json.dumps(facts))
        """,
        {"FAKE_ULDAQ_DEVICES": "0", "FAKE_ULDAQ_LOG": str(log)},
    )
    assert facts == {
        "inventory": [],
        "connect": ["DEV_NOT_FOUND", 6, "Device not found"],
        "unknown_product": ["BAD_DESCRIPTOR", 100001, "Invalid descriptor"],
    }
    assert log_lines(log) == [
        f"ulConnectDaqDevice {SERIAL} -> 6",
        f"ulReleaseDaqDevice {SERIAL} -> 0",
        # uldaq's DaqDevice.__del__ releases even a device whose creation failed
        "ulReleaseDaqDevice - -> 2",
    ]

    out_of_order = run(
        """
        device = DaqDevice(get_daq_device_inventory(InterfaceType.USB)[0])
        ai = device.get_ai_device()
        def read():
            return ai.a_in(0, AiInputMode.SINGLE_ENDED, Range.BIP10VOLTS, AInFlag.DEFAULT)
        before = error_of(read)
        device.release()
        print(json.dumps([before[0], error_of(read)[0]]))
        """,
        {},
    )
    assert out_of_order == ["NO_CONNECTION_ESTABLISHED", "BAD_DEV_HANDLE"]


@pytest.mark.parametrize(
    ("name", "value", "message"),
    [
        ("FAKE_ULDAQ_AI_RANGES", "BIP11VOLTS", "'BIP11VOLTS' is not a uldaq.Range name"),
        ("FAKE_ULDAQ_FAIL", "ulAInn:1:DEAD_DEV", "'ulAInn' is not a libuldaq function"),
        ("FAKE_ULDAQ_FAIL", "ulAIn:1:DEAD", "'DEAD' is not a uldaq.ULError name"),
        ("FAKE_ULDAQ_FAIL", "ulAIn:0:DEAD_DEV", "call number: '0' is not a number from 1"),
        ("FAKE_ULDAQ_FAIL", "ulAIn:DEAD_DEV", "is not FUNC:N:CODE or FUNC:N:CODE:once"),
        ("FAKE_ULDAQ_AI", "1,x", "FAKE_ULDAQ_AI: 'x' is not a number"),
        ("FAKE_ULDAQ_DEVICES", "17", "FAKE_ULDAQ_DEVICES: '17' is not a number from 0 to 16"),
    ],
)
def test_a_bad_setting_stops_the_process_with_a_message(
    name: str, value: str, message: str
) -> None:
    proc = harness.run_python(
        "from uldaq import get_daq_device_inventory, InterfaceType\n"
        "get_daq_device_inventory(InterfaceType.USB)\n",
        {name: value},
    )
    assert proc.returncode == 2
    assert f"fake_uldaq: {name}" in proc.stderr
    assert message in proc.stderr


def test_import_uldaq_without_the_library_raises_oserror(tmp_path: Path) -> None:
    proc = harness.run_python(
        textwrap.dedent(
            """
            import ctypes.util
            if ctypes.util.find_library("uldaq"):
                print("system libuldaq:", ctypes.util.find_library("uldaq"))
            else:
                try:
                    import uldaq
                except OSError as exc:
                    print("OSError:", exc)
            """
        ),
        {"LD_LIBRARY_PATH": str(tmp_path)},  # an empty directory
    )
    out = harness.assert_ok(proc).strip()
    if out.startswith("system libuldaq:"):
        # A real libuldaq is installed system-wide, so the import cannot fail
        # here; the libuldaq.so.1 link still makes the other tests load the fake.
        return
    assert out == "OSError: libuldaq.so: cannot open shared object file: No such file or directory"
