"""The run's summary as label/value rows: what an operator reads before the figures."""

from __future__ import annotations

from collections.abc import Callable
from functools import partial
from typing import Any, Literal

from prctl.records.reader import RunRecord
from prctl.records.schema import Meta, optional

Read = Callable[[Meta], object]


def _final(joint: Literal["theta_rad", "xoa_m"]) -> Read:
    def read(meta: Meta) -> object:
        final = meta["final"]
        return None if final is None else final[joint]

    return read


#: (label, how to read the value, unit shown after it): typed reads, so mypy follows a
#: renamed meta key here too
ROWS: tuple[tuple[str, Read, str], ...] = (
    ("status", lambda m: m["status"].value, ""),
    ("reason", lambda m: m["reason"], ""),
    ("problems", lambda m: m["problems"], ""),
    ("rig", lambda m: m["rig"], ""),
    ("board", lambda m: m["board"], ""),
    ("mode", lambda m: m["mode"], ""),
    ("outputs zeroed", lambda m: m["outputs_zeroed"], ""),
    ("target x", lambda m: m["target"]["x_m"], "m"),
    ("target y", lambda m: m["target"]["y_m"], "m"),
    ("start θ", lambda m: m["start"]["theta_rad"], "rad"),
    ("start xoa", lambda m: m["start"]["xoa_m"], "m"),
    ("planned θ", lambda m: m["planned"]["theta_rad"], "rad"),
    ("planned xoa", lambda m: m["planned"]["xoa_m"], "m"),
    ("final θ", _final("theta_rad"), "rad"),
    ("final xoa", _final("xoa_m"), "m"),
    ("error x (per unit)", lambda m: m["error_pu"]["x"], ""),
    ("error y (per unit)", lambda m: m["error_pu"]["y"], ""),
    ("period", lambda m: m["timing"]["period_s"], "s"),
    ("ticks", lambda m: m["timing"]["ticks"], ""),
    ("lateness p50", lambda m: m["timing"]["lateness_p50_s"], "s"),
    ("lateness p99", lambda m: m["timing"]["lateness_p99_s"], "s"),
    ("lateness max", lambda m: m["timing"]["lateness_max_s"], "s"),
    ("overruns", lambda m: m["timing"]["overruns"], ""),
    ("skipped periods", lambda m: m["timing"]["skipped_periods"], ""),
    ("started", lambda m: m["times"]["started"], ""),
    ("prctl version", lambda m: m["software"]["prctl"], ""),
)
#: the top-level scalars ROWS shows (the rest are listed after them)
SHOWN = frozenset({"status", "reason", "rig", "board", "mode", "outputs_zeroed"})


def format_value(value: Any, unit: str = "") -> str:
    if value is None:
        return "–"
    if isinstance(value, list):
        return "; ".join(str(item) for item in value) or "none"
    if isinstance(value, bool):
        text = "yes" if value else "no"
    elif isinstance(value, float):
        text = f"{value:.6g}"
    else:
        text = str(value)
    return f"{text} {unit}" if unit else text


def summary_rows(record: RunRecord) -> list[tuple[str, str]]:
    """The fixed rows, then any other scalar top-level meta value the runner added."""
    rows = [
        (label, format_value(optional(partial(read, record.meta)), unit))
        for label, read, unit in ROWS
    ]
    for key, value in record.meta.items():
        if key not in SHOWN and not isinstance(value, dict | list):
            rows.append((key, format_value(value)))
    return rows
