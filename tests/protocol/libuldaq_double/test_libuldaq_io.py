"""The simulated device's normal life: exports, inventory, info, reads and writes, ranges."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

from tests.protocol.libuldaq_double.child import SERIAL, log_lines, run

#: builds and symbol-checks the libuldaq double
pytestmark = pytest.mark.slow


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
