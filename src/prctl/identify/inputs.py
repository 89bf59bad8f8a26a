"""What `identify --from` is given, checked where the records are read, before any fit.

A record is the operator's input like a config: one whose `identify` block was forged
(segments that are not a list of `{axis, start, stop}`), that was recorded on another
rig, or whose pots say nothing (never read, or never moved), is refused in one line
naming the record, as every other damaged record is, rather than ending in a traceback
or in a "fit" of the config's own values.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from prctl.config import RigConfig
from prctl.errors import ConfigError
from prctl.identify.excitation import AXES, Axis
from prctl.identify.fit import Window
from prctl.identify.usable import NotIdentifiedError
from prctl.records.reader import RunRecord
from prctl.records.schema import missing_as_none
from prctl.runner.sensors import ai_lsb
from prctl.text import shown

#: a pot whose readings spread over fewer A/D counts than this never moved: its noise
#: alone spreads it over a few counts
MIN_POT_SPREAD_COUNTS = 8


def _refused(record: RunRecord, what: str) -> ConfigError:
    return ConfigError(f"cannot fit this record: {what}", source=str(record.path))


def check_record(config: RigConfig, record: RunRecord) -> None:
    """A record given with `--from`: of this rig, its segments well formed."""
    check_rig(config, record)
    check_segments(record)


def check_segments(record: RunRecord) -> None:
    """An identify record's `identify.segments`: a list of `{axis, start, stop}` within
    the record's ticks; refused (`ConfigError`, one line) otherwise."""
    if missing_as_none(lambda: record.meta["kind"]) != "identify":
        return
    identify = missing_as_none(lambda: record.meta["identify"])
    segments = identify.get("segments") if isinstance(identify, Mapping) else None
    if not isinstance(segments, list):
        raise _refused(record, "meta.json's identify.segments is not a list of segments")
    for i, segment in enumerate(segments):
        where = f"meta.json's identify.segments[{i}]"
        if not isinstance(segment, Mapping):
            raise _refused(record, f"{where} is {shown(segment)}, not an object")
        axis, start, stop = (segment.get(key) for key in ("axis", "start", "stop"))
        if axis not in AXES:
            raise _refused(record, f"{where}.axis is {shown(axis)}; expected theta or xoa")
        bounds = [v for v in (start, stop) if isinstance(v, int) and not isinstance(v, bool)]
        if len(bounds) != 2 or not 0 <= bounds[0] < bounds[1]:
            raise _refused(
                record,
                f"{where} start {shown(start)} and stop {shown(stop)} are not ticks "
                "0 <= start < stop",
            )


def check_rig(config: RigConfig, record: RunRecord) -> None:
    """The record was made on the rig being fitted (its name in meta.json)."""
    recorded = missing_as_none(lambda: record.meta["rig"])
    if recorded != config.name:
        raise _refused(
            record,
            f"it was recorded on the rig {shown(recorded)}, not {shown(config.name)}; "
            f"fit it with --rig {recorded}, or give a record of {config.name}",
        )


def check_pots(config: RigConfig, plan: Mapping[Axis, Sequence[Window]]) -> None:
    """Each fitted axis's pot was read and moved in some window; refused otherwise."""
    lsb = ai_lsb(config)
    for axis, windows in plan.items():
        readings = np.concatenate([w.pot for w in windows]) if windows else np.zeros(0)
        read = readings[np.isfinite(readings)]
        sources = ", ".join(sorted({w.source for w in windows}))
        if read.size == 0:
            raise NotIdentifiedError(
                f"cannot fit {axis}: its pot has no reading in the played ticks "
                "(every one NaN); nothing written",
                source=sources,
            )
        spread = float(read.max() - read.min()) / lsb
        if spread < MIN_POT_SPREAD_COUNTS:
            raise NotIdentifiedError(
                f"cannot fit {axis}: its pot never moved (its readings spread over "
                f"{spread:.1f} A/D counts, under {MIN_POT_SPREAD_COUNTS}); the data cannot "
                "determine the motor's values; nothing written",
                source=sources,
            )
