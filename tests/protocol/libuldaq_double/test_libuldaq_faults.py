"""What goes wrong on purpose: injected errors, absent devices, misuse, bad settings, no library."""

from __future__ import annotations

import textwrap
from pathlib import Path
from typing import Any

import pytest

from tests.doubles.libuldaq import harness
from tests.protocol.libuldaq_double.child import SERIAL, log_lines, run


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
        ("FAKE_ULDAQ_NO_PACER", "dio", "'dio' is not ao, ai or 1 (both)"),
        ("FAKE_ULDAQ_AI_BURST", "0", "FAKE_ULDAQ_AI_BURST: '0' is not a number from 1"),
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
