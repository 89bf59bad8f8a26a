"""The paced scans of the double, as for a USB-1608GX-2AO: capabilities, the rate the
pacer sets, the start checks in the real library's order, the counts (AO ahead of the
D/A, AI in USB bursts), the end noticed late, the D/A holding its last value."""

from __future__ import annotations

import itertools
import textwrap
from pathlib import Path
from typing import Any

import pytest

from tests.protocol.libuldaq_double.child import SERIAL, log_lines, run

SCANS = """
import time
from uldaq import (
    AInScanFlag, AOutScanFlag, ScanOption, ScanStatus, WaitType, create_float_buffer,
)
IO = ScanOption.DEFAULTIO
device = open_first()
ai, ao = device.get_ai_device(), device.get_ao_device()
BIP10 = Range.BIP10VOLTS
SE = AiInputMode.SINGLE_ENDED

def table(*pairs):
    buf = create_float_buffer(2, len(pairs))
    for k, (a, b) in enumerate(pairs):
        buf[2 * k], buf[2 * k + 1] = a, b
    return buf

def ao_scan(buf, rate=100.0, options=IO, flags=AOutScanFlag.DEFAULT, lo=0, hi=1, rng=BIP10,
            n=None):
    n = len(buf) // (hi - lo + 1) if n is None else n
    return ao.a_out_scan(lo, hi, rng, n, rate, options, flags, buf)

def ai_scan(buf, n, rate=100.0, options=IO, lo=0, hi=3, mode=SE, rng=Range.BIP5VOLTS):
    return ai.a_in_scan(lo, hi, mode, rng, n, rate, options, AInScanFlag.DEFAULT, buf)

def finish():
    device.disconnect()
    device.release()
"""

CLOCK = 64e6


def scans(code: str, env: dict[str, str]) -> Any:
    """Run SCANS then code (indented as a test writes it) in a child; its last JSON."""
    return run(SCANS + textwrap.dedent(code), env)


def test_capabilities_are_those_of_a_usb_1608gx_2ao() -> None:
    facts = scans(
        """
        ao_info, ai_info = ao.get_info(), ai.get_info()
        facts = {
            "ao": [ao_info.has_pacer(), [o.name for o in ao_info.get_scan_options()],
                   ao_info.get_min_scan_rate(), ao_info.get_max_scan_rate(),
                   ao_info.get_max_throughput(), ao_info.get_fifo_size()],
            "ai": [ai_info.has_pacer(), [o.name for o in ai_info.get_scan_options()],
                   ai_info.get_min_scan_rate(), ai_info.get_max_scan_rate(),
                   ai_info.get_max_throughput(), ai_info.get_fifo_size()],
        }
        finish()
        print(json.dumps(facts))
        """,
        {},
    )
    ao_options = ["SINGLEIO", "BLOCKIO", "CONTINUOUS", "EXTCLOCK", "EXTTRIGGER", "RETRIGGER"]
    assert facts == {
        "ao": [True, ao_options, pytest.approx(CLOCK / 0xFFFFFFFF), 500000.0, 1e6, 4096],
        "ai": [
            True,
            [*ao_options, "BURSTMODE"],
            pytest.approx(CLOCK / 0xFFFFFFFF),
            500000.0,
            500000.0,
            8192,
        ],
    }


def test_the_rate_set_is_the_pacer_clock_over_a_whole_number() -> None:
    rates = scans(
        """
        buf, abuf = table((0, 0)), create_float_buffer(1, 4)
        rates = []
        for rate in (100.0, 333.0, 0.001, 500000.0):
            rates.append(ao_scan(buf, rate))
            ao.scan_stop()
            rates.append(ai_scan(abuf, 4, rate, hi=0))
            ai.scan_stop()
        finish()
        print(json.dumps(rates))
        """,
        {},
    )
    # 64 MHz / 640000 is exact; / 192192 is not 333; the minimum is not checked at the
    # start, the period saturates at 2**32 ticks
    expected = [100.0, CLOCK / 192192, CLOCK / 2**32, 500000.0]
    assert rates == [pytest.approx(r, rel=1e-12) for r in expected for _ in (0, 1)]


def test_start_checks_in_the_real_order_and_outputs_refused_while_a_scan_runs() -> None:
    errors = scans(
        """
        buf, abuf = table((0, 0), (1, 1)), create_float_buffer(4, 10)
        name = lambda e: e and e[0]
        out = {"ao": [name(error_of(ao_scan, buf, *args)) for args in [
            (0.0,), (-1.0,), (500001.0,), (float("nan"),),
            (100.0, ScanOption.SINGLEIO | ScanOption.BLOCKIO, AOutScanFlag.DEFAULT, 0, 2),
            (100.0, IO, AOutScanFlag.DEFAULT, 0, 2),
            (100.0, IO, AOutScanFlag.DEFAULT, 0, 1, Range.BIP5VOLTS),
            (100.0, ScanOption.BURSTIO),
            (100.0, IO, 4),
            (100.0, IO, AOutScanFlag.DEFAULT, 0, 1, BIP10, 0),
            (100.0, ScanOption.EXTTRIGGER),  # accepted by the real checks, not simulated
        ]]}
        out["ai"] = [name(error_of(ai_scan, abuf, *args)) for args in [
            (10, 125001.0),  # 4 channels: above the 500 kS/s throughput
            (10, 0.0),
            (0, 100.0),
            (10, 100.0, ScanOption.SINGLEIO | ScanOption.BURSTIO),
            (10, 100.0, IO, 0, 16),
            (10, 100.0, IO, 0, 8, AiInputMode.DIFFERENTIAL),
            (10, 100.0, IO, 0, 3, AiInputMode.PSEUDO_DIFFERENTIAL),
            (10, 100.0, IO, 0, 3, SE, Range.BIP20VOLTS),
            (10, 100.0, ScanOption.BURSTIO),
        ]]
        long = create_float_buffer(2, 1000)
        ao_scan(long)
        ai_scan(abuf, 10, 10.0)
        out["running"] = [name(e) for e in [
            error_of(ao_scan, long, -1.0),  # ALREADY_ACTIVE before BAD_RATE
            error_of(ai_scan, abuf, 10, -1.0),
            error_of(ao.a_out_list, 0, 1, [BIP10, BIP10], AOutListFlag.DEFAULT, [0.0, 0.0]),
            error_of(ao.a_out, 0, BIP10, AOutFlag.DEFAULT, 0.0),
            error_of(ao.a_out, 0, BIP10, AOutFlag.DEFAULT, 11.0),  # BAD_DA_VAL comes first
            error_of(ai.a_in, 0, SE, Range.BIP5VOLTS, AInFlag.DEFAULT),
        ]]
        ao.scan_stop()
        ai.scan_stop()
        out["stopped"] = [
            error_of(ao.a_out_list, 0, 1, [BIP10, BIP10], AOutListFlag.DEFAULT, [0.0, 0.0]),
            error_of(ai.a_in, 0, SE, Range.BIP5VOLTS, AInFlag.DEFAULT),
        ]
        device.disconnect()
        out["disconnected"] = [name(error_of(ao_scan, buf)), name(error_of(ai_scan, abuf, 10))]
        device.release()
        print(json.dumps(out))
        """,
        {},
    )
    assert errors == {
        "ao": [
            "BAD_RATE",
            "BAD_RATE",
            "BAD_RATE",
            "BAD_RATE",
            "BAD_OPTION",
            "BAD_AO_CHAN",
            "BAD_RANGE",
            "BAD_OPTION",
            "BAD_FLAG",
            "BAD_SAMPLE_COUNT",
            "BAD_OPTION",
        ],
        "ai": [
            "BAD_RATE",
            "BAD_RATE",
            "BAD_SAMPLE_COUNT",
            "BAD_OPTION",
            "BAD_AI_CHAN",
            "BAD_AI_CHAN",
            "BAD_INPUT_MODE",
            "BAD_RANGE",
            "BAD_OPTION",
        ],
        "running": [
            "ALREADY_ACTIVE",
            "ALREADY_ACTIVE",
            "ALREADY_ACTIVE",
            "ALREADY_ACTIVE",
            "BAD_DA_VAL",
            "ALREADY_ACTIVE",
        ],
        "stopped": [None, None],
        "disconnected": ["NO_CONNECTION_ESTABLISHED", "NO_CONNECTION_ESTABLISHED"],
    }


def test_without_an_ao_pacer_scans_are_bad_dev_type_and_single_point_still_works() -> None:
    facts = scans(
        """
        info = ao.get_info()
        buf = table((0, 0))
        facts = {
            "ao": [info.has_pacer(), info.get_scan_options(), info.get_max_scan_rate()],
            "ai_pacer": ai.get_info().has_pacer(),
            "scan": error_of(ao_scan, buf)[0],
            "status": error_of(ao.get_scan_status)[0],
            "write": error_of(ao.a_out_list, 0, 1, [BIP10, BIP10], AOutListFlag.DEFAULT,
                              [1.0, 1.0]),
        }
        finish()
        print(json.dumps(facts))
        """,
        {"FAKE_ULDAQ_NO_PACER": "ao"},
    )
    assert facts == {
        "ao": [False, [], 0.0],
        "ai_pacer": True,
        "scan": "BAD_DEV_TYPE",
        "status": "BAD_DEV_TYPE",
        "write": None,
    }


def test_ao_count_runs_ahead_of_the_dac_by_the_queued_transfers_and_the_fifo() -> None:
    counts = scans(
        """
        buf = create_float_buffer(2, 3000)
        ao_scan(buf, 1000.0)
        status, xfer = ao.get_scan_status()
        first = [status.name, xfer.current_scan_count, xfer.current_total_count,
                 xfer.current_index]
        ao.scan_stop()
        status, xfer = ao.get_scan_status()
        finish()
        print(json.dumps([first, status.name]))
        """,
        {},
    )
    # at 1000 Hz a transfer holds one scan: 32 transfers and the 4 KiB FIFO (1024
    # two-channel scans) beyond the scan just put out, or more if the machine is slow
    [status, count, total, index], after = counts
    assert status == "RUNNING"
    assert 1 + 32 + 1024 <= count < 1100
    assert (total, index) == (2 * count, 2 * count - 2)
    assert after == "IDLE"


@pytest.mark.slow
def test_ao_end_is_noticed_late_and_the_dac_holds_the_last_sample(log: Path) -> None:
    seen = scans(
        """
        # 30 samples at 100 Hz: the D/A is done after 0.3 s; the library asks the device
        # 0.25 s after the last transfer (at the start: they all fit) then every 0.1 s
        pairs = [(1.25, -2.5)] * 10 + [(12.0, -12.0)] + [(1.25, -2.5)] * 19
        buf = table(*pairs)
        ao_scan(buf)
        t0 = time.monotonic()
        counts = {ao.get_scan_status()[1].current_scan_count}
        refused = error_of(ao.a_out, 0, BIP10, AOutFlag.DEFAULT, 0.0)[0]
        while ao.get_scan_status()[0] == ScanStatus.RUNNING and time.monotonic() - t0 < 5:
            counts.add(ao.get_scan_status()[1].current_scan_count)
            time.sleep(0.005)
        idle_after = time.monotonic() - t0
        ao_scan(buf)
        time.sleep(0.055)
        ao.scan_stop()
        finish()
        print(json.dumps([sorted(counts), refused, idle_after]))
        """,
        {"FAKE_ULDAQ_LOG": str(log)},
    )
    counts, refused, idle_after = seen
    assert counts == [30]
    assert refused == "ALREADY_ACTIVE"
    assert idle_after >= 0.35 - 0.005
    lines = log_lines(log)
    played = [line.split() for line in lines if line.startswith("aoscan-played")]
    first = played[:30]
    assert [int(p[2]) for p in first] == list(range(30))
    times = [float(p[3]) for p in first]
    assert all(abs(b - a - 0.01) < 1e-6 for a, b in itertools.pairwise(times))
    # a scan clamps what the range cannot give (no BAD_DA_VAL), to the top code
    assert {p[4] for p in first} == {"1.250000,-2.500000", "9.999695,-10.000000"}
    assert first[10][4] == "9.999695,-10.000000"
    end = next(line for line in lines if line.startswith("aoscan-end"))
    assert end == f"aoscan-end {SERIAL} 30 {times[0] + 0.3:.6f} 1.250000,-2.500000"
    # the second scan, stopped after 0.055 s: six samples out, the sixth held
    second = played[30:]
    stop = next(line for line in lines if line.startswith("aoscan-stop")).split()
    assert 6 <= len(second) == int(stop[2])
    assert stop[4] == second[-1][4]


@pytest.mark.slow
def test_ai_counts_arrive_in_bursts_of_128_samples_then_the_rest_at_the_end(
    tmp_path: Path, log: Path
) -> None:
    script = tmp_path / "ai.csv"
    script.write_text("".join(f"{k / 100},{-k / 100},{k / 50},4\n" for k in range(100)))
    seen = scans(
        """
        buf = create_float_buffer(4, 100)
        ai_scan(buf, 100)
        t0 = time.monotonic()
        counts = []
        while time.monotonic() - t0 < 5:
            status, xfer = ai.get_scan_status()
            counts.append([status.name, xfer.current_total_count, xfer.current_index])
            if status == ScanStatus.IDLE:
                break
            time.sleep(0.01)
        data = list(buf)
        finish()
        print(json.dumps([counts, data]))
        """,
        {"FAKE_ULDAQ_AI_FILE": str(script), "FAKE_ULDAQ_LOG": str(log)},
    )
    counts, data = seen
    running = [total for status, total, _ in counts if status == "RUNNING"]
    assert all(total % 128 == 0 for total in running)
    assert sorted(set(running)) == [0, 128, 256, 384]
    assert counts[-1] == ["IDLE", 400, 396]
    # every scan sample is one read of its channel: row k of the script is scan k
    assert data == [v for k in range(100) for v in (k / 100, -k / 100, k / 50, 4.0)]
    assert any(line.startswith(f"aiscan-end {SERIAL} 100 ") for line in log_lines(log))


@pytest.mark.slow
def test_scan_wait_returns_at_the_end_or_times_out() -> None:
    seen = scans(
        """
        buf = table(*[(0.0, 0.0)] * 5)
        ao_scan(buf)
        ao.scan_wait(WaitType.WAIT_UNTIL_DONE, 5.0)
        finite = ao.get_scan_status()[0].name
        ao_scan(buf, 100.0, ScanOption.CONTINUOUS)
        t0 = time.monotonic()
        timed_out = error_of(ao.scan_wait, WaitType.WAIT_UNTIL_DONE, 0.2)[0]
        waited = time.monotonic() - t0
        still = ao.get_scan_status()[0].name
        ao.scan_stop()
        abuf = create_float_buffer(4, 10)
        ai_scan(abuf, 10)
        ai.scan_wait(WaitType.WAIT_UNTIL_DONE, -1)
        ai_done = ai.get_scan_status()[1].current_scan_count
        finish()
        print(json.dumps([finite, timed_out, waited, still, ai_done]))
        """,
        {},
    )
    finite, timed_out, waited, still, ai_done = seen
    assert (finite, timed_out, still, ai_done) == ("IDLE", "TIMEDOUT", "RUNNING", 10)
    assert waited >= 0.2


def test_disconnecting_stops_the_scans(log: Path) -> None:
    scans(
        """
        ao_scan(create_float_buffer(2, 1000))
        ai_scan(create_float_buffer(4, 1000), 1000)
        finish()
        print("{}")
        """,
        {"FAKE_ULDAQ_LOG": str(log)},
    )
    events = [line.split()[0] for line in log_lines(log) if not line.startswith("aoscan-played")]
    assert events == [
        "ulConnectDaqDevice",
        "ulAOutScan",
        "ulAInScan",
        "aoscan-stop",
        "aiscan-stop",
        "ulDisconnectDaqDevice",
        "ulReleaseDaqDevice",
    ]
