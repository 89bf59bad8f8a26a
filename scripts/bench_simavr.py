"""The serial-bridge firmware's timing in simulated cycles (16 MHz ATmega328P, simavr).

Builds hal/serial-bridge/simavr/ and prints, from the cycle marks of its benchmark build
(bench.c), the CRC's cycles per byte, decoding's per received byte and the last byte of
a request; then, from the real firmware's UART trace, each step's span from the
request's first start bit to the reply's last stop bit, against PROTOCOL.md's budget:

    python scripts/bench_simavr.py [--repeat 20]
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import serial

from prctl.boards.serial.simavr import F_CPU, SimulatedBridge, round_trips
from prctl.config import load_rig

SIMAVR = Path(__file__).resolve().parents[1] / "hal" / "serial-bridge" / "simavr"
PROGRAM = SIMAVR / "build" / "serial-bridge-sim"
FIRMWARE = SIMAVR.parent / "firmware" / "build" / "serial-bridge.elf"
BENCH = SIMAVR / "build" / "bench.elf"
#: PROTOCOL.md's worked requests, their reply lengths, and the budget it gives each, s
STEPS = {
    "HELLO": ("A5 5A 00 00 01 DC BD", 35),
    "EXCHANGE": ("A5 5A 04 01 02 00 08 FF 0B 2A 1E", 20),
    "ZERO": ("A5 5A 00 02 03 9A 9D", 8),
}


def cycles(seconds: float) -> int:
    return round(seconds * F_CPU)


def bench(log: Path) -> None:
    rig = load_rig("prototype")
    with SimulatedBridge(rig, PROGRAM, BENCH, log) as bridge:
        bridge.wait()
        at = dict(bridge.marks())
    per = [
        ("CRC, per byte (64 bytes)", (at[2] - at[1]) / 64),
        ("decoding, per received byte (EXCHANGE's first 10)", (at[3] - at[2]) / 10),
        ("EXCHANGE's last byte: decode, handle, encode (I/O stubbed)", at[4] - at[3]),
        ("decoding, per received byte (HELLO's first 6)", (at[5] - at[4]) / 6),
        ("HELLO's last byte: decode, handle, encode", at[6] - at[5]),
    ]
    for what, n in per:
        print(f"{what:60s} {n:8.1f} cycles {n / F_CPU * 1e6:8.2f} us")


def spans(log: Path, repeat: int) -> None:
    rig = load_rig("prototype")
    with SimulatedBridge(rig, PROGRAM, FIRMWARE, log, trace=True) as bridge:
        port = serial.serial_for_url(bridge.path, baudrate=1_000_000, timeout=2.0)
        for _ in range(repeat):
            for request, reply_len in STEPS.values():
                port.write(bytes.fromhex(request))
                if len(port.read(reply_len)) != reply_len:
                    sys.exit("error: the firmware did not answer")
                time.sleep(0.005)
        port.close()
        trips = round_trips(bridge.uart())
        overruns = bridge.overruns()
    print(f"{'step':10s} {'median':>16s} {'max':>16s}  (first request bit -> last reply bit)")
    for k, name in enumerate(STEPS):
        spans_s = [t.span_s for t in trips[k :: len(STEPS)]]
        med, top = statistics.median(spans_s), max(spans_s)
        print(
            f"{name:10s} {cycles(med):7d} cycles {med * 1e6:4.0f} us "
            f"{cycles(top):6d} cycles {top * 1e6:4.0f} us"
        )
    print(f"bytes the real UART would have lost: {overruns}")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeat", type=int, default=20, help="round trips per step")
    args = parser.parse_args()
    subprocess.run(["make", "-s", "-C", str(SIMAVR), "all", "bench"], check=True)
    with tempfile.TemporaryDirectory() as tmp:
        bench(Path(tmp) / "bench.log")
        spans(Path(tmp) / "uart.log", args.repeat)
    return 0


if __name__ == "__main__":
    sys.exit(main())
