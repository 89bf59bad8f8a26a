"""The run's summary as label/value rows: what an operator reads before the figures.

Values are shown in display units, not the record's SI: lengths in the operator's unit
(inches by default, the unit bare lengths are typed in) with millimetres beside them,
times in milliseconds, per-unit errors in percent. A row the record has no value for is
left out rather than shown empty.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from functools import partial
from typing import Any, Literal

from prctl.records.reader import RunRecord
from prctl.records.schema import Meta, optional
from prctl.units import shown_length

Read = Callable[[Meta], object]
Show = Callable[[Any], str]

#: the length unit of the report unless the operator names another (bare lengths' unit)
DEFAULT_LENGTH_UNIT = "in"
MS_PER_S = 1e3


def _final(joint: Literal["theta_rad", "xoa_m"]) -> Read:
    def read(meta: Meta) -> object:
        final = meta["final"]
        return None if final is None else final[joint]

    return read


def _text(value: Any) -> str:
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, list):
        return "; ".join(str(item) for item in value)
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


def _angle(value: float) -> str:
    return f"{value:.4g} rad ({math.degrees(value):.3g}°)"


def _ms(value: float) -> str:
    return f"{value * MS_PER_S:.3g} ms"


def _percent(value: float) -> str:
    return f"{value:+.2%}"


def _length_in(unit: str) -> Show:
    def show(value: float) -> str:
        return shown_length(value, unit)

    return show


def _rows(length: Show) -> tuple[tuple[str, Read, Show], ...]:
    """(label, how to read the value, how to show it): typed reads, so mypy follows a
    renamed meta key here too."""
    return (
        ("status", lambda m: m["status"].value, _text),
        ("reason", lambda m: m["reason"], _text),
        ("problems", lambda m: m["problems"], _text),
        ("rig", lambda m: m["rig"], _text),
        ("board", lambda m: m["board"], _text),
        ("mode", lambda m: m["mode"], _text),
        ("outputs zeroed", lambda m: m["outputs_zeroed"], _text),
        ("target x", lambda m: m["target"]["x_m"], length),
        ("target y", lambda m: m["target"]["y_m"], length),
        ("start θ", lambda m: m["start"]["theta_rad"], _angle),
        ("start xoa", lambda m: m["start"]["xoa_m"], length),
        ("planned θ", lambda m: m["planned"]["theta_rad"], _angle),
        ("planned xoa", lambda m: m["planned"]["xoa_m"], length),
        ("final θ", _final("theta_rad"), _angle),
        ("final xoa", _final("xoa_m"), length),
        ("picture point error x, of target x", lambda m: m["error_pu"]["x"], _percent),
        ("picture point error y, of target y", lambda m: m["error_pu"]["y"], _percent),
        ("period", lambda m: m["timing"]["period_s"], _ms),
        ("ticks", lambda m: m["timing"]["ticks"], _text),
        ("lateness p50", lambda m: m["timing"]["lateness_p50_s"], _ms),
        ("lateness p99", lambda m: m["timing"]["lateness_p99_s"], _ms),
        ("lateness max", lambda m: m["timing"]["lateness_max_s"], _ms),
        ("overruns", lambda m: m["timing"]["overruns"], _text),
        ("skipped periods", lambda m: m["timing"]["skipped_periods"], _text),
        ("started", lambda m: m["times"]["started"], _text),
        ("prctl version", lambda m: m["software"]["prctl"], _text),
    )


#: the top-level scalars the fixed rows show (the rest are listed after them)
SHOWN = frozenset({"status", "reason", "rig", "board", "mode", "outputs_zeroed"})


def format_value(value: Any, unit: str = "") -> str:
    """A value with its unit; "–" where there is none (a joint that was not to move)."""
    if value is None:
        return "–"
    text = _text(value)
    return f"{text} {unit}" if unit else text


def _present(value: object) -> bool:
    return value is not None and value != [] and value != ""


def summary_rows(
    record: RunRecord, length_unit: str = DEFAULT_LENGTH_UNIT
) -> list[tuple[str, str]]:
    """The fixed rows the record has values for, then any other scalar top-level meta
    value the runner added; lengths in `length_unit` (a unit name `units` knows)."""
    rows = []
    for label, read, show in _rows(_length_in(length_unit)):
        value = optional(partial(read, record.meta))
        if _present(value):
            rows.append((label, show(value)))
    for key, value in record.meta.items():
        if key not in SHOWN and not isinstance(value, dict | list) and _present(value):
            rows.append((key, _text(value)))
    return rows
