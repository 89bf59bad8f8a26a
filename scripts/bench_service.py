"""The live service's move timing while its API is busy, and how fast an abort acts.

Starts `prctl serve` on `sim://` (the prototype rig, a quick start pose) with the loop
at SCHED_FIFO (`--rt-priority`, the API process stays SCHED_OTHER), then runs `--moves`
moves of the rig's 3.6 s while `--pollers` clients poll `status` at `--rate` Hz each
(a connection a poll, as `prctl status` does) and `--flooders` processes send bad
requests as fast as the service answers (random bytes, malformed and unreachable
moves, 60 000-deep JSON, oversized lines, trickled half requests). Then one more move,
aborted mid-way: the abort's round trip, and the time until `status` shows the move
ended (its outputs zeroed, its record final).

Prints: aborted moves, lateness p50/p99/max over every tick of the moves, overruns,
the pollers' status round trip and refusals, and the abort's figures. Targets (issue
12): 0 aborted, lateness p99 < 0.5 ms, the abort answered and acted on within 0.5 s.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import os
import random
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np

from prctl.config_files import shipped_dir
from prctl.records.reader import load_run

BAD_REQUESTS = [
    b'{"op":"move","x":"9**9**9 in","y":"0.1378"}',
    b'{"op":"move","x":"10**1000000 in","y":"0.1378"}',
    b'{"op":"move","x":"u/0","y":"((("}',
    b'{"op":"move","x":"2","y":"2"}',
    b'{"op":"move","x":',
    b'{"op":"fly"}',
    b'{"op":"zero"}',
    b'{"op":"runs","limit":5}',
    b'{"op":"status","x":' + b"[" * 60_000,
    b"x" * (70 * 1024),
]
#: half requests each flooding process keeps open
HALF_REQUESTS = 3


def fast_rig(directory: Path) -> Path:
    text = (shipped_dir() / "prototype.toml").read_text()
    text = text.replace("start_samples = 2500", "start_samples = 50")
    path = directory / "bench.toml"
    path.write_text(text)
    return path


def call(path: str, request: bytes, timeout: float = 30.0) -> dict[str, Any]:
    with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as sock:
        sock.settimeout(timeout)
        sock.connect(path)
        sock.sendall(request + b"\n")
        buffer = b""
        while not buffer.endswith(b"\n"):
            chunk = sock.recv(65536)
            if not chunk:
                break
            buffer += chunk
    reply: dict[str, Any] = json.loads(buffer.splitlines()[-1]) if buffer else {"ok": None}
    return reply


def poller(path: str, rate: float, stop: threading.Event, out: dict[str, list[float]]) -> None:
    period = 1.0 / rate
    due = time.monotonic() + random.random() * period
    while not stop.is_set():
        time.sleep(max(0.0, due - time.monotonic()))
        due += period
        started = time.perf_counter()
        try:
            reply = call(path, b'{"op":"status"}', timeout=5)
        except OSError:
            out["errors"].append(1.0)
            continue
        if reply.get("ok"):
            out["rtt"].append(time.perf_counter() - started)
        else:
            out["refused"].append(1.0)


def polling_process(path: str, clients: int, rate: float, results: Any, stop: Any) -> None:
    """`clients` poller threads in one process, their figures put on `results` at the end."""
    event = threading.Event()
    out: dict[str, list[float]] = {"rtt": [], "refused": [], "errors": []}
    threads = [
        threading.Thread(target=poller, args=(path, rate, event, out), daemon=True)
        for _ in range(clients)
    ]
    for thread in threads:
        thread.start()
    stop.wait()
    event.set()
    for thread in threads:
        thread.join()
    results.put(out)


def flooding_process(path: str, seed: int, results: Any, stop: Any) -> None:
    rng = random.Random(seed)
    sent = 0
    #: half requests left to the service's deadline, a few at a time (more would hold
    #: every ordinary slot, and the moves of this bench would be refused as busy)
    halves: list[tuple[float, socket.socket]] = []
    while not stop.is_set():
        try:
            if halves and halves[0][0] < time.monotonic():
                halves.pop(0)[1].close()
            if len(halves) < HALF_REQUESTS:
                sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
                sock.connect(path)
                sock.sendall(b'{"op":"st')
                halves.append((time.monotonic() + 11.0, sock))
            elif rng.random() < 0.3:
                garbage = bytes(rng.randrange(256) for _ in range(rng.randrange(1, 2000)))
                call(path, garbage.replace(b"\n", b" "), timeout=5)
            else:
                call(path, rng.choice(BAD_REQUESTS), timeout=5)
        except (OSError, ValueError):
            pass
        sent += 1
    results.put({"bad_requests": sent})


def wait_ended(path: str, run_dir: str, poll_s: float) -> None:
    while True:
        try:
            status = call(path, b'{"op":"status"}')
        except BlockingIOError:  # the listen queue full: the load at work
            continue
        if status.get("ok") and status["state"] == "idle" and status["last"]["dir"] == run_dir:
            return
        time.sleep(poll_s)


def start_move(path: str) -> str:
    """A move's run directory, asked again while the flood's zeroes and unreachable
    moves (handed to the loop process between moves) hold the service busy."""
    while True:
        reply = call(path, b'{"op":"move","x":"0.1378","y":"0.1378"}')
        if reply.get("ok"):
            return str(reply["run_dir"])
        assert reply.get("error") == "busy", reply
        time.sleep(0.05)


def bench(args: argparse.Namespace) -> dict[str, Any]:
    with tempfile.TemporaryDirectory() as tmp:
        directory = Path(tmp)
        path = str(directory / "api.sock")
        serve = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "prctl",
                "serve",
                "--rig",
                str(fast_rig(directory)),
                "--socket",
                path,
                "--runs-dir",
                str(directory / "runs"),
                "--rt-priority",
                str(args.rt_priority),
            ],
            stdin=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        context = multiprocessing.get_context("spawn")
        results = context.Queue()
        stop = context.Event()
        workers = []
        try:
            while not Path(path).exists():
                time.sleep(0.05)
            call(path, b'{"op":"status"}')
            per_process = 10
            for first in range(0, args.pollers, per_process):
                clients = min(per_process, args.pollers - first)
                workers.append(
                    context.Process(
                        target=polling_process, args=(path, clients, args.rate, results, stop)
                    )
                )
            workers += [
                context.Process(target=flooding_process, args=(path, seed, results, stop))
                for seed in range(args.flooders)
            ]
            for worker in workers:
                worker.start()
            time.sleep(2.0)  # the load is up
            run_dirs = []
            for _ in range(args.moves):
                run_dirs.append(start_move(path))
                wait_ended(path, run_dirs[-1], 0.1)
            aborted_dir = start_move(path)
            time.sleep(1.0)
            sent = time.perf_counter()
            answer = call(path, b'{"op":"abort"}')
            answered = time.perf_counter()
            wait_ended(path, aborted_dir, 0.005)
            acted = time.perf_counter()
            assert answer.get("aborting"), answer
        finally:
            stop.set()
            figures = [results.get(timeout=30) for _ in workers]
            for worker in workers:
                worker.join()
            serve.send_signal(signal.SIGTERM)
            serve.wait(30)
        records = [load_run(run_dir) for run_dir in run_dirs]
        aborted = load_run(aborted_dir).meta
    lateness = np.concatenate([record.samples["lateness_s"] for record in records])
    lateness = lateness[np.isfinite(lateness)]
    rtt = np.array([t for f in figures for t in f.get("rtt", [])])
    p50, p99 = np.percentile(lateness, [50, 99])
    return {
        "moves": args.moves,
        "pollers": args.pollers,
        "poll_rate_hz": args.rate,
        "flooders": args.flooders,
        "cpus": os.cpu_count(),
        "sched_policy": records[0].meta["rt"]["sched_policy"],
        "aborted": sum(record.meta["status"] != "completed" for record in records),
        "statuses": [record.meta["status"] for record in records],
        "ticks": int(lateness.size),
        "overruns": sum(record.meta["timing"]["overruns"] for record in records),
        "lateness_p50_ms": float(p50) * 1e3,
        "lateness_p99_ms": float(p99) * 1e3,
        "lateness_max_ms": float(lateness.max()) * 1e3,
        "status_polls": int(rtt.size),
        "status_refused": int(sum(len(f.get("refused", [])) for f in figures)),
        "status_errors": int(sum(len(f.get("errors", [])) for f in figures)),
        "status_rtt_p50_ms": float(np.percentile(rtt, 50)) * 1e3,
        "status_rtt_p99_ms": float(np.percentile(rtt, 99)) * 1e3,
        "bad_requests": sum(f.get("bad_requests", 0) for f in figures),
        "abort_answered_ms": (answered - sent) * 1e3,
        "abort_acted_on_ms": (acted - sent) * 1e3,
        "aborted_move": {"status": aborted["status"], "outputs_zeroed": aborted["outputs_zeroed"]},
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--moves", type=int, default=5)
    parser.add_argument("--pollers", type=int, default=50, help="status clients")
    parser.add_argument("--rate", type=float, default=10.0, help="polls per second per client")
    parser.add_argument("--flooders", type=int, default=2, help="processes sending bad requests")
    parser.add_argument("--rt-priority", type=int, default=40)
    print(json.dumps(bench(parser.parse_args()), indent=2))


if __name__ == "__main__":
    main()
