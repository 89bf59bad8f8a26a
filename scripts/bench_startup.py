"""Start-up time of `prctl --help` and `prctl check-config`, as JSON.

Each command runs `--repeat` times as a fresh process; the figures are the median and
the minimum wall time in seconds. Python's own start-up is measured beside them so the
difference is what prctl adds.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time


def wall(cmd: list[str], repeat: int) -> dict[str, float]:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        subprocess.run(cmd, check=True, capture_output=True)
        times.append(time.perf_counter() - start)
    return {"median_s": statistics.median(times), "min_s": min(times)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeat", type=int, default=10)
    args = parser.parse_args()
    py = [sys.executable]
    figures = {
        "python -c pass": wall([*py, "-c", "pass"], args.repeat),
        "prctl --help": wall([*py, "-m", "prctl", "--help"], args.repeat),
        "prctl check-config prototype --json": wall(
            [*py, "-m", "prctl", "check-config", "prototype", "--json"], args.repeat
        ),
    }
    print(json.dumps(figures, indent=2))


if __name__ == "__main__":
    main()
