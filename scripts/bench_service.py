"""The live service's move timing, quiet and under a storm of API requests, as JSON.

Each scenario starts `prctl serve` on `sim://` (the prototype rig with a quick start
pose) in a subprocess, runs one move of the rig's 3.6 s through the socket, and reads
its record: lateness, overruns. "storm" has `--clients` threads send requests as fast
as the service answers for the whole move: random bytes, malformed JSON, refused moves
and zeroes (busy), `runs` and `status` (whose round trip is timed). With
`--rt-priority N` each scenario also runs with the loop at SCHED_FIFO N.
"""

from __future__ import annotations

import argparse
import json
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

from prctl.config import shipped_dir

REQUESTS = [
    b'{"op":"status"}',
    b'{"op":"runs","limit":5}',
    b'{"op":"move","x":"0.1","y":"0.1"}',
    b'{"op":"move","x":"u/0","y":"((("}',
    b'{"op":"zero"}',
    b'{"op":"fly"}',
    b'{"op":"move","x":',
]


def fast_rig(directory: Path) -> Path:
    text = (shipped_dir() / "prototype.toml").read_text()
    text = text.replace("start_samples = 2500", "start_samples = 50")
    path = directory / "bench.toml"
    path.write_text(text)
    return path


def call(path: str, request: bytes) -> dict[str, Any]:
    with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as sock:
        sock.settimeout(30)
        sock.connect(path)
        sock.sendall(request + b"\n")
        buffer = b""
        while not buffer.endswith(b"\n"):
            chunk = sock.recv(65536)
            if not chunk:
                break
            buffer += chunk
    reply: dict[str, Any] = json.loads(buffer.splitlines()[-1])
    return reply


def storm(path: str, stop: threading.Event, seed: int, stats: dict[str, Any]) -> None:
    rng = random.Random(seed)
    while not stop.is_set():
        if rng.random() < 0.3:
            garbage = bytes(rng.randrange(256) for _ in range(rng.randrange(1, 2000)))
            request = garbage.replace(b"\n", b" ")
        else:
            request = rng.choice(REQUESTS)
        t = time.perf_counter()
        call(path, request)
        if request == REQUESTS[0]:
            stats["status_rtt_s"].append(time.perf_counter() - t)
        stats["requests"] += 1


def scenario(clients: int, rt_priority: int | None) -> dict[str, Any]:
    with tempfile.TemporaryDirectory() as tmp:
        directory = Path(tmp)
        path = str(directory / "api.sock")
        args = ["--rt-priority", str(rt_priority)] if rt_priority is not None else []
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
                *args,
            ],
            stdin=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        try:
            while not Path(path).exists():
                time.sleep(0.05)
            reply = call(path, b'{"op":"move","x":"0.1378","y":"0.1378"}')
            stop = threading.Event()
            stats: list[dict[str, Any]] = [
                {"requests": 0, "status_rtt_s": []} for _ in range(clients)
            ]
            threads = [
                threading.Thread(target=storm, args=(path, stop, i, stats[i]), daemon=True)
                for i in range(clients)
            ]
            started = time.perf_counter()
            for thread in threads:
                thread.start()
            while call(path, REQUESTS[0])["state"] != "idle":
                time.sleep(0.1)
            stop.set()
            for thread in threads:
                thread.join()
            elapsed = time.perf_counter() - started
        finally:
            serve.send_signal(signal.SIGTERM)
            serve.wait(30)
        meta = json.loads((Path(reply["run_dir"]) / "meta.json").read_text())
    timing = meta["timing"]
    rtt = np.array([t for s in stats for t in s["status_rtt_s"]])
    result: dict[str, Any] = {
        "clients": clients,
        "rt_priority": rt_priority,
        "sched_policy": meta["rt"]["sched_policy"],
        "status": meta["status"],
        "ticks": timing["ticks"],
        "overruns": timing["overruns"],
        "lateness_p50_s": timing["lateness_p50_s"],
        "lateness_p99_s": timing["lateness_p99_s"],
        "lateness_max_s": timing["lateness_max_s"],
        "requests_per_s": sum(s["requests"] for s in stats) / elapsed,
    }
    if rtt.size:
        result["status_rtt_p50_s"] = float(np.percentile(rtt, 50))
        result["status_rtt_p99_s"] = float(np.percentile(rtt, 99))
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--clients", type=int, default=4, help="storm threads")
    parser.add_argument("--rt-priority", type=int, default=None)
    args = parser.parse_args()
    priorities = [None] if args.rt_priority is None else [None, args.rt_priority]
    results = [
        scenario(clients, priority) for priority in priorities for clients in (0, args.clients)
    ]
    print(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()
