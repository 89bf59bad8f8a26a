"""From run records to the windows the fit plays: which ticks, which D/A volts, which pot.

An identify record names its stretches in meta.json (`identify.stretches`): each axis is
fitted on its own, each stretch's holds and its square apart, from the pose the rig rested
at just before them; its ramps, up to just after break-away, are windows of their own for
Ts. A record with segments only (before the excitation watched the joint) gives each axis
its segment's ticks. An ordinary
move (or any record without segments) gives both axes one window each over all the
ticks whose D/A volts were written, from the recorded start pose; a move shows fewer of
the motor's values (`fit.MOVE_KEYS`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from prctl.errors import ConfigError
from prctl.identify.excitation import AXES, Axis
from prctl.identify.fit import EXPERIMENT_KEYS, MOVE_KEYS, Window
from prctl.plan.planner import Pose
from prctl.records.reader import RunRecord
from prctl.records.schema import missing_as_none
from prctl.replay import recorded_start, written_ticks

POT_COLUMN = {"theta": "ai1_v", "xoa": "ai3_v"}
#: ticks averaged for the pose a later segment starts from (the rig rests before it)
REST_TICKS = 20
#: a window shorter than this (an early abort) says too little to fit
MIN_TICKS = 50


def is_experiment(record: RunRecord) -> bool:
    identify = missing_as_none(lambda: record.meta["identify"])
    return missing_as_none(lambda: record.meta["kind"]) == "identify" and bool(
        identify and identify["segments"]
    )


def _pose_before(record: RunRecord, tick: int) -> Pose:
    if tick == 0:
        return recorded_start(record)
    samples = record.samples
    rest = slice(max(tick - REST_TICKS, 0), tick)
    return Pose(
        theta=float(np.nanmean(samples["theta_rad"][rest])),
        xoa=float(np.nanmean(samples["xoa_m"][rest])),
    )


def _window(record: RunRecord, axis: Axis, start: int, stop: int) -> Window:
    samples = record.samples
    part = slice(start, stop)
    return Window(
        axis=axis,
        start=_pose_before(record, start),
        dac_theta=samples["ao0_v"][part],
        dac_xoa=samples["ao1_v"][part],
        pot=samples[POT_COLUMN[axis]][part],
        source=str(record.path),
    )


def record_windows(record: RunRecord, axes: Sequence[Axis] = AXES) -> list[Window]:
    """The record's windows for `axes` (an aborted record's are cut where it stopped)."""
    samples = record.samples
    written = written_ticks(samples["ao0_v"], samples["ao1_v"])
    if is_experiment(record) and (stretches := record.meta["identify"].get("stretches")):
        # each stretch's holds and its square apart, each from where the joint rested
        # before it: a stick a count off then costs that piece alone, not all that follow
        spans = [
            (stretch["axis"], int(a), min(int(b), written))
            for stretch in stretches
            if stretch["axis"] in axes
            for a, b in (
                (stretch["start"], stretch["square_start"]),
                (stretch["square_start"], stretch["stop"]),
            )
        ]
    elif is_experiment(record):
        spans = [
            (segment["axis"], int(segment["start"]), min(int(segment["stop"]), written))
            for segment in record.meta["identify"]["segments"]
            if segment["axis"] in axes
        ]
    else:
        spans = [(axis, 0, written) for axis in axes]
    return [_window(record, axis, a, b) for axis, a, b in spans if b - a >= MIN_TICKS]


def fit_plan(records: Sequence[RunRecord], axes: Sequence[Axis]) -> dict[Axis, list[Window]]:
    """Per axis, the windows of all records; refuses an axis that none of them excited."""
    plan: dict[Axis, list[Window]] = {axis: [] for axis in axes}
    for record in records:
        for window in record_windows(record, axes):
            plan[window.axis].append(window)
    empty = [axis for axis, windows in plan.items() if not windows]
    if empty:
        raise ConfigError(
            f"no record gives {MIN_TICKS} or more played ticks for {', '.join(empty)}; "
            "fit from a longer record or choose --axis",
            key="--from",
        )
    return plan


#: ticks past where a ramp saw the joint move that its window for Ts keeps
RAMP_AFTER = 10


def ramp_windows(records: Sequence[RunRecord], axis: Axis) -> list[Window]:
    """The experiments' ramps of `axis`, each until just after the joint was seen moving:
    short windows in which Ts alone (the tick the shaft let go) decides the residual."""
    return [
        _window(record, axis, int(s["start"]), int(s["ramp_stop"]) + RAMP_AFTER)
        for record in records
        if is_experiment(record)
        for s in record.meta["identify"].get("stretches", [])
        if s["axis"] == axis
    ]


def breakaway_dac(records: Sequence[RunRecord], axis: Axis) -> float | None:
    """The least D/A volts at which an experiment's ramps saw the axis move (the slow
    ramps' are the nearest), or None when no record is an experiment that drove it."""
    seen = [
        float(stretch["breakaway_dac_v"])
        for record in records
        if is_experiment(record)
        for stretch in record.meta["identify"].get("stretches", [])
        if stretch["axis"] == axis and stretch["breakaway_dac_v"] > 0.0
    ]
    return min(seen) if seen else None


def fit_keys(records: Sequence[RunRecord]) -> tuple[str, ...]:
    """All four values when an experiment is among the records; else what a move shows."""
    return EXPERIMENT_KEYS if any(is_experiment(r) for r in records) else MOVE_KEYS
