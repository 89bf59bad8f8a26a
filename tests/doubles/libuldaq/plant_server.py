"""The plant behind the libuldaq double: the rig's physics answering its A/D reads.

With ``FAKE_ULDAQ_PLANT`` naming this server's Unix socket, the double (plant.c) asks it,
synchronously inside the call that needs it, for every A/D sample it reads, single-point
or scanned, and tells it every D/A change: single-point writes, and a D/A scan's whole
table at its start. The server is a separate process rather than a callback into the
host's Python because the host may be killed: the board it stands for keeps playing its
scan, so the server plays on the rest of that table into the plant and the double's log
(what the dead process could no longer write), and a later process finds the D/A where the
table left it.

The physics are sim://'s (prctl.plant.Plant, the converters, the amplifier, sim://'s URL
options for the plant, start pose, noise and seed), wired as on the rig: A/D channels
``daq.channels.ai`` read D/A ``ao[0]``, the theta pot, D/A ``ao[1]``, the xoa pot; other
channels read 0 V. The plant integrates on its step grid with each D/A change applied at
the nearest step; the A/D of the double, not this server, saturates and scales.

    python -m tests.doubles.libuldaq.plant_server --socket PATH [--rig model] [--options Q]

prints ``ready`` once it listens and serves until SIGTERM. The protocol is in plant.c;
``state SERIAL`` (for tests) answers ``ok`` and a JSON object of the plant's state.
"""

from __future__ import annotations

import argparse
import json
import math
import random
import selectors
import signal
import socket
import sys
import time
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path
from typing import TextIO

from prctl.boards.registry import BoardUrl
from prctl.boards.sim.options import SimOptions, parse_sim_options
from prctl.config import RigConfig, load_rig
from prctl.plant import Plant
from prctl.plant.electronics import motor_volts

MAX_CHANS = 64  # as the double's


@dataclass
class AoScan:
    """A D/A scan's table: scan k puts out volts[k % n] on channels lo.. at t0 + k dt."""

    t0: float
    dt: float
    n: int
    lo: int
    continuous: bool
    volts: list[tuple[float, ...]]
    stop: float = math.inf
    next_k: int = 0  # the next scan the plant has not yet been given

    def time(self, k: int) -> float:
        return self.t0 + k * self.dt

    def has(self, k: int) -> bool:
        return (self.continuous or k < self.n) and self.time(k) <= self.stop

    @property
    def end(self) -> float:
        """When the D/A has played the last scan (inf: it plays until stopped)."""
        return math.inf if self.continuous else self.time(self.n)


@dataclass
class Orphan:
    """A scan whose host has gone: its log lines, written as their times come."""

    log: Path
    next_k: int
    end_logged: bool = False


@dataclass
class Device:
    """One simulated device (by serial): its D/A, the plant it drives, its scan."""

    serial: str
    rig: RigConfig
    options: SimOptions
    plant: Plant = field(init=False)
    rng: random.Random = field(init=False)
    t_plant: float = -math.inf
    dac: list[float] = field(default_factory=lambda: [0.0] * MAX_CHANS)
    writes: deque[tuple[float, tuple[float, ...]]] = field(default_factory=deque)
    scan: AoScan | None = None
    logged_until: float = -math.inf  # the double's log shows the scan up to here
    clients: int = 0
    orphan: Orphan | None = None

    def __post_init__(self) -> None:
        self.plant = Plant(self.options.plant, self.options.start)
        self.rng = random.Random(self.options.seed)

    # ---- the D/A's timeline ----

    def write(self, t: float, volts: tuple[float, ...]) -> None:
        self.writes.append((t, volts))

    def start_scan(self, scan: AoScan) -> None:
        self.scan = scan

    def stop_scan(self, t: float) -> None:
        if self.scan is not None:
            self.scan.stop = min(self.scan.stop, t)

    def _next_change(self, t: float) -> tuple[float, int, tuple[float, ...]] | None:
        """The earliest D/A change at or before t not yet applied: (time, first channel,
        volts), taken off its queue."""
        write = self.writes[0] if self.writes and self.writes[0][0] <= t else None
        scan = self.scan
        sample = scan is not None and scan.has(scan.next_k) and scan.time(scan.next_k) <= t
        if write is not None and not (sample and scan and scan.time(scan.next_k) < write[0]):
            self.writes.popleft()
            return write[0], 0, write[1]
        if sample and scan is not None:
            k = scan.next_k
            scan.next_k += 1
            return scan.time(k), scan.lo, scan.volts[k % scan.n]
        return None

    # ---- the plant ----

    def _motor_volts(self) -> tuple[float, float]:
        ao = self.rig.daq.channels.ao
        return motor_volts(self.options.plant, (self.dac[ao[0]], self.dac[ao[1]]))

    def _integrate_to(self, t: float) -> None:
        volts = self._motor_volts()
        if self.t_plant == -math.inf or (volts == (0.0, 0.0) and self.plant.at_rest):
            self.t_plant = max(self.t_plant, t)  # nothing changes: the grid moves along
            return
        steps = round((t - self.t_plant) / self.plant.step)
        if steps > 0:
            self.plant.advance(*volts, steps * self.plant.step)
            self.t_plant += steps * self.plant.step

    def advance(self, t: float) -> None:
        """The plant at time t, every D/A change up to t applied in order. A time before
        the plant's (a request out of order) leaves it where it is."""
        while (change := self._next_change(t)) is not None:
            tc, lo, volts = change
            self._integrate_to(tc)
            self.dac[lo : lo + len(volts)] = volts
        self._integrate_to(t)

    def read(self, t: float, channel: int) -> float:
        self.advance(t)
        ai = self.rig.daq.channels.ai
        ao = self.rig.daq.channels.ao
        if channel == ai[0]:
            return self.dac[ao[0]]
        if channel == ai[2]:
            return self.dac[ao[1]]
        if channel not in (ai[1], ai[3]):
            return 0.0
        axis = self.rig.theta if channel == ai[1] else self.rig.xoa
        joint = self.plant.theta if channel == ai[1] else self.plant.xoa
        volts = (joint - axis.sensor_offset) / axis.sensor_gain
        sigma = self.options.noise
        return volts + self.rng.gauss(0.0, sigma) if sigma else volts

    def state(self) -> dict[str, object]:
        if self.clients == 0:
            self.advance(time.monotonic())
        return {
            "t": self.t_plant,
            "theta": self.plant.theta,
            "xoa": self.plant.xoa,
            "dac": self.dac[:4],
            "scan_end": None if self.scan is None else min(self.scan.end, self.scan.stop),
        }

    # ---- a scan whose host has gone ----

    def orphan_lines(self, now: float) -> list[str]:
        """The log lines of the orphaned scan whose time has come by now."""
        scan, orphan = self.scan, self.orphan
        if scan is None or orphan is None:
            return []
        lines = []
        while scan.has(orphan.next_k) and scan.time(orphan.next_k) <= now:
            k = orphan.next_k
            volts = ",".join(f"{v:.6f}" for v in scan.volts[k % scan.n])
            lines.append(f"aoscan-played {self.serial} {k} {scan.time(k):.6f} {volts}")
            orphan.next_k += 1
        if not orphan.end_logged and scan.end <= min(now, scan.stop):
            last = ",".join(f"{v:.6f}" for v in scan.volts[scan.n - 1])
            lines.append(f"aoscan-end {self.serial} {scan.n} {scan.end:.6f} {last}")
            orphan.end_logged = True
        if orphan.end_logged or (not scan.has(orphan.next_k) and scan.stop < scan.end):
            self.orphan = None
        return lines

    def next_orphan_time(self) -> float:
        scan, orphan = self.scan, self.orphan
        if scan is None or orphan is None:
            return math.inf
        return scan.time(orphan.next_k) if scan.has(orphan.next_k) else scan.end


@dataclass
class Client:
    sock: socket.socket
    log: Path | None = None
    buffer: bytes = b""
    serials: set[str] = field(default_factory=set)


class Server:
    """Serves the double's requests, one line at a time, from any number of processes."""

    def __init__(self, rig: RigConfig, options: SimOptions) -> None:
        self.rig = rig
        self.options = options
        self.devices: dict[str, Device] = {}

    def device(self, serial: str) -> Device:
        if serial not in self.devices:
            self.devices[serial] = Device(serial, self.rig, self.options)
        return self.devices[serial]

    def handle(self, client: Client, line: str) -> str:
        words = line.split()
        if not words:
            return "error: empty request"
        verb, args = words[0], words[1:]
        if verb == "hello":
            client.log = None if line[6:] == "-" else Path(line[6:])
            return "ok"
        if not args:
            return f"error: {verb} needs a serial"
        dev = self.device(args[0])
        if verb == "state":  # a test looking in, not a host
            return "ok " + json.dumps(dev.state())
        if args[0] not in client.serials:
            client.serials.add(args[0])
            dev.clients += 1
            if dev.orphan is not None:  # a new host: the real library stops the scan
                dev.stop_scan(time.monotonic())
                dev.orphan = None
        nums = [float(a) for a in args[1:]]
        if verb == "ao":
            dev.write(nums[0], tuple(nums[1:]))
        elif verb == "ai":
            return f"ok {dev.read(nums[0], int(nums[1])):.17g}"
        elif verb == "ais":
            t0, dt = nums[0], nums[1]
            count, lo, hi = (int(v) for v in nums[2:5])
            values = [dev.read(t0 + k * dt, ch) for k in range(count) for ch in range(lo, hi + 1)]
            return "ok " + " ".join(f"{v:.17g}" for v in values)
        elif verb == "aos":
            n, lo, hi, cont = (int(v) for v in nums[2:6])
            flat, chans = nums[6:], hi - lo + 1
            volts = [tuple(flat[k * chans : (k + 1) * chans]) for k in range(n)]
            dev.start_scan(AoScan(nums[0], nums[1], n, lo, bool(cont), volts))
        elif verb == "aostop":  # the double has logged the stop
            dev.stop_scan(nums[0])
            dev.logged_until = max(dev.logged_until, nums[0])
        elif verb == "sync":
            dev.logged_until = nums[0]
        else:
            return f"error: unknown request {verb!r}"
        return "ok"

    def gone(self, client: Client) -> None:
        """The client's process ended (or closed): its scans play on, logged here."""
        for serial in client.serials:
            dev = self.devices[serial]
            dev.clients -= 1
            scan = dev.scan
            if dev.clients or scan is None or client.log is None:
                continue
            if min(scan.end, scan.stop) <= dev.logged_until:
                continue  # the double logged it all
            k = max(0, math.floor((dev.logged_until - scan.t0) / scan.dt))  # then exact:
            while scan.time(k) <= dev.logged_until:
                k += 1
            dev.orphan = Orphan(client.log, k)
            now = time.monotonic()
            append(client.log, [f"plant: the host of {serial} is gone at {now:.6f}"])
            append(client.log, dev.orphan_lines(now))

    def play_orphans(self) -> float:
        """Log what orphaned scans played by now; return when the next line is due."""
        now = time.monotonic()
        due = math.inf
        for dev in self.devices.values():
            if dev.orphan is not None:
                log = dev.orphan.log
                append(log, dev.orphan_lines(now))
            due = min(due, dev.next_orphan_time())
        return due


def append(log: Path, lines: list[str]) -> None:
    if lines:
        with log.open("a") as fh:
            fh.write("".join(line + "\n" for line in lines))


def serve(path: Path, server: Server, out: TextIO) -> None:
    sel = selectors.DefaultSelector()
    listener = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    listener.bind(str(path))
    listener.listen(16)
    sel.register(listener, selectors.EVENT_READ, None)
    print("ready", file=out, flush=True)
    while True:
        due = server.play_orphans()
        timeout = None if due == math.inf else max(0.0, due - time.monotonic())
        for key, _ in sel.select(timeout):
            if key.data is None:
                conn, _ = listener.accept()
                sel.register(conn, selectors.EVENT_READ, Client(conn))
                continue
            client: Client = key.data
            try:
                serve_client(server, client)
            except OSError:  # ended (EOF), or killed with a request unanswered
                sel.unregister(client.sock)
                client.sock.close()
                server.gone(client)


def serve_client(server: Server, client: Client) -> None:
    """Answer the client's complete lines; OSError once it has gone."""
    chunk = client.sock.recv(1 << 16)
    if not chunk:
        raise ConnectionResetError("end of stream")
    client.buffer += chunk
    while b"\n" in client.buffer:
        raw, client.buffer = client.buffer.split(b"\n", 1)
        try:
            reply = server.handle(client, raw.decode())
        except (ValueError, IndexError) as exc:
            reply = f"error: {exc} in {raw[:60]!r}"
        client.sock.sendall(reply.encode() + b"\n")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="the plant behind the libuldaq double")
    parser.add_argument("--socket", required=True, type=Path)
    parser.add_argument("--rig", default="model")
    parser.add_argument("--options", default="", help="sim:// URL options, e.g. theta=0.1")
    args = parser.parse_args(argv)
    rig = load_rig(args.rig)
    query = dict(pair.split("=", 1) for pair in args.options.split("&") if pair)
    if "fault" in query:
        parser.error("the plant server simulates no faults: use FAKE_ULDAQ_FAIL")
    options = parse_sim_options(BoardUrl(f"sim://?{args.options}", "sim", "", query), rig)
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(0))
    try:
        serve(args.socket, Server(rig, options), sys.stdout)
    finally:
        args.socket.unlink(missing_ok=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
