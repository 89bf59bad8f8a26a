"""The run's summary as label/value rows: what an operator reads before the figures."""

from __future__ import annotations

from typing import Any

from prctl.records.reader import RunRecord

#: (label, dotted meta key, unit shown after the value)
ROWS = (
    ("status", "status", ""),
    ("reason", "reason", ""),
    ("problems", "problems", ""),
    ("rig", "rig", ""),
    ("board", "board", ""),
    ("mode", "mode", ""),
    ("outputs zeroed", "outputs_zeroed", ""),
    ("target x", "target.x_m", "m"),
    ("target y", "target.y_m", "m"),
    ("start θ", "start.theta_rad", "rad"),
    ("start xoa", "start.xoa_m", "m"),
    ("planned θ", "planned.theta_rad", "rad"),
    ("planned xoa", "planned.xoa_m", "m"),
    ("final θ", "final.theta_rad", "rad"),
    ("final xoa", "final.xoa_m", "m"),
    ("error x (per unit)", "error_pu.x", ""),
    ("error y (per unit)", "error_pu.y", ""),
    ("period", "timing.period_s", "s"),
    ("ticks", "timing.ticks", ""),
    ("lateness p50", "timing.lateness_p50_s", "s"),
    ("lateness p99", "timing.lateness_p99_s", "s"),
    ("lateness max", "timing.lateness_max_s", "s"),
    ("overruns", "timing.overruns", ""),
    ("skipped periods", "timing.skipped_periods", ""),
    ("started", "times.started", ""),
    ("prctl version", "software.prctl", ""),
)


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
    rows = [(label, format_value(record.value(key), unit)) for label, key, unit in ROWS]
    shown = {key for _, key, _ in ROWS}
    for key, value in record.meta.items():
        if key not in shown and not isinstance(value, dict | list):
            rows.append((key, format_value(value)))
    return rows
