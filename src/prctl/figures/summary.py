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
from typing import Any, Literal, get_args

from prctl.records.reader import RunRecord
from prctl.records.schema import Meta, missing_as_none
from prctl.units import DEFAULT_LENGTH_UNIT, shown_length

Read = Callable[[Meta], object]
Show = Callable[[Any], str]
Row = tuple[str, Read, Show]
Joint = Literal["theta_rad", "xoa_m"]
Stage = Literal["start", "planned", "final"]
#: the top-level values shown first (the rest are listed after the rows)
TopKey = Literal["status", "reason", "problems", "rig", "board", "mode", "outputs_zeroed"]
TimingKey = Literal[
    "period_s",
    "ticks",
    "lateness_p50_s",
    "lateness_p99_s",
    "lateness_max_s",
    "overruns",
    "skipped_periods",
]

MS_PER_S = 1e3
#: the rows' keys in the order shown (the literals are the one list: mypy checks each read)
TOP: tuple[TopKey, ...] = get_args(TopKey)
STAGES: tuple[Stage, ...] = get_args(Stage)
TIMING: tuple[TimingKey, ...] = get_args(TimingKey)
#: the top-level scalars the fixed rows show (the rest are listed after them)
SHOWN = frozenset(TOP)


def _label(key: str) -> str:
    """A meta key as a row's label: `lateness_p50_s` is "lateness p50"."""
    return key.removesuffix("_s").replace("_", " ")


def _top(key: TopKey) -> Read:
    return lambda meta: meta[key]


def _joint(stage: Stage, joint: Joint) -> Read:
    def read(meta: Meta) -> object:
        pose = meta[stage]
        return None if pose is None else pose[joint]

    return read


def _timing(key: TimingKey) -> Read:
    return lambda meta: meta["timing"][key]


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


def _rows(length: Show) -> list[Row]:
    """(label, how to read the value, how to show it): typed reads (the keys are
    literals), so mypy follows a renamed meta key here too."""
    joints: tuple[tuple[str, Joint, Show], ...] = (
        ("θ", "theta_rad", _angle),
        ("xoa", "xoa_m", length),
    )
    return [
        *((_label(key), _top(key), _text) for key in TOP),
        ("target x", lambda m: m["target"]["x_m"], length),
        ("target y", lambda m: m["target"]["y_m"], length),
        *(
            (f"{stage} {name}", _joint(stage, joint), show)
            for stage in STAGES
            for name, joint, show in joints
        ),
        ("picture point error x, of target x", lambda m: m["error_pu"]["x"], _percent),
        ("picture point error y, of target y", lambda m: m["error_pu"]["y"], _percent),
        # a key in seconds ends in `_s`: shown in ms; the others are counts
        *((_label(key), _timing(key), _ms if key.endswith("_s") else _text) for key in TIMING),
        ("started", lambda m: m["times"]["started"], _text),
        ("prctl version", lambda m: m["software"]["prctl"], _text),
    ]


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
        value = missing_as_none(partial(read, record.meta))
        if _present(value):
            rows.append((label, show(value)))
    for key, value in record.meta.items():
        if key not in SHOWN and not isinstance(value, dict | list) and _present(value):
            rows.append((key, _text(value)))
    return rows
