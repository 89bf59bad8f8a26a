"""How long the quantity grammar takes to read, or refuse, one text, as JSON.

Each figure is the median and the 99th percentile of `--repeat` runs, in microseconds
per text, after pint's registry is built (its one-off cost is printed apart). "first" texts have
their unit expression's SI factor computed afresh each time (the cache cleared), the
others hit it, as a config's repeated units and a service's repeated requests do.
"""

from __future__ import annotations

import argparse
import contextlib
import functools
import json
import statistics
import time
from collections.abc import Callable

from prctl.errors import ConfigError
from prctl.units import _pint_si_factor, cli_quantity, registry

TEXTS = {
    "bare number '0.1378'": "0.1378",
    "'3.5 mm'": "3.5 mm",
    "'8.3711e-5 ozf*in*s**2'": "8.3711e-5 ozf*in*s**2",
    "refused '9**9**9 in'": "9**9**9 in",
    "refused '10**3000000 in'": "10**3000000 in",
    "refused '1e309 in'": "1e309 in",
    "refused 64 KiB": "7" * 65536,
    "refused '1 m**99'": "1 m**99",
    "refused '1 furlongz'": "1 furlongz",
}


def read(text: str, si_unit: str = "m") -> None:
    with contextlib.suppress(ConfigError):
        cli_quantity(text, bare_unit="in", si_unit=si_unit, option="--x")


def micros(call: Callable[[], None], repeat: int) -> dict[str, float]:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        call()
        times.append((time.perf_counter() - start) * 1e6)
    p99 = statistics.quantiles(times, n=100)[98]
    return {"median_us": round(statistics.median(times), 2), "p99_us": round(p99, 2)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeat", type=int, default=2000)
    args = parser.parse_args()
    start = time.perf_counter()
    registry()
    figures: dict[str, object] = {"pint registry build (once), s": time.perf_counter() - start}
    for name, text in TEXTS.items():
        si_unit = "kg*m**2" if "ozf" in name else "m"
        figures[name] = micros(functools.partial(read, text, si_unit), args.repeat)

    def first(text: str = "8.3711e-5 ozf*in*s**2") -> None:
        _pint_si_factor.cache_clear()
        read(text, "kg*m**2")

    figures["first '8.3711e-5 ozf*in*s**2'"] = micros(first, args.repeat // 10)
    print(json.dumps(figures, indent=2))


if __name__ == "__main__":
    main()
