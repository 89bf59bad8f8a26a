"""Building `meta.json` (docs/design.md §8, §9): SI values, unit-suffixed names, nested keys.

The runner hands over plain values (the start pose and the picture error already in
their `records.schema` shape), so the record's floor needs nothing from the runner's.
"""

from __future__ import annotations

import platform
import sys
from dataclasses import asdict
from datetime import datetime
from typing import Any, cast

import numpy as np

import prctl
from prctl.boards.base import Board
from prctl.clock import Clock
from prctl.config import RigConfig
from prctl.plan.inverse_model import CommandTable
from prctl.records.schema import (
    COLUMNS,
    PHASES,
    CountsMeta,
    ErrorMeta,
    FinalMeta,
    IdentifyMeta,
    Kind,
    Meta,
    Mode,
    PacingMeta,
    PlannedMeta,
    ReachedMeta,
    RunStatus,
    SettleMeta,
    StartMeta,
    TargetMeta,
    TimingMeta,
)


def now_iso() -> str:
    return datetime.now().astimezone().isoformat(timespec="milliseconds")


def software() -> dict[str, str]:
    return {
        "prctl": prctl.__version__,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "platform": sys.platform,
    }


def planned_meta(table: CommandTable) -> PlannedMeta:
    """Where the table ends and how long it plays (shown before the move, recorded)."""
    tr = table.trajectory
    return {
        "theta_rad": float(tr.theta[-1]),
        "xoa_m": float(tr.xoa[-1]),
        "move_time_s": float(tr.t[-1]),
        "table_ticks": tr.ticks,
        "table_clipped": {"theta": table.theta.clipped, "xoa": table.xoa.clipped},
    }


def initial_meta(
    *,
    rig: RigConfig,
    board: Board,
    board_url: str,
    clock: Clock,
    target: TargetMeta,
    start: StartMeta,
    table: CommandTable,
    mode: Mode,
    settle_ticks: int,
    kind: Kind,
    identify: IdentifyMeta | None,
    pacing: PacingMeta | None = None,
) -> Meta:
    """Everything known before the loop starts; `status` is `running`."""
    tr = table.trajectory
    meta: Meta = {
        "status": RunStatus.RUNNING,
        "reason": "",
        "mode": mode,
        "rig": rig.name,
        "rig_source": rig.source,
        "board": board_url,
        "board_info": asdict(board.info),
        "config": rig.raw,
        "target": target,
        "start": start,
        "planned": planned_meta(table),
        "final": None,
        "error_pu": {"x": None, "y": None},
        "timing": {
            "period_s": rig.control.period,
            "ticks": 0,
            "table_ticks": tr.ticks,
            "settle_ticks": settle_ticks,
            "clock": type(clock).__name__,
            "max_overruns_in_row": rig.control.max_overruns_in_row,
            "max_gap_s": rig.control.max_gap,
        },
        "clipped_samples": {"theta": 0, "xoa": 0, "total": 0},
        "outputs_zeroed": False,
        "samples": {"file": "samples.csv", "columns": list(COLUMNS), "phases": list(PHASES)},
        "software": software(),
        "times": {"started": now_iso(), "ended": None},
    }
    if mode == "pid":
        meta["pid"] = {
            "theta": rig.theta.pid.model_dump()
            | {"units": "V/rad, V/(rad*s), V*s/rad; derivative_cutoff Hz, tolerance rad"},
            "xoa": rig.xoa.pid.model_dump()
            | {"units": "V/m, V/(m*s), V*s/m; derivative_cutoff Hz, tolerance m"},
        }
    meta["kind"] = kind
    if identify is not None:
        meta["identify"] = identify
    if pacing is not None:
        meta["pacing"] = pacing
    return meta


def final_meta(
    meta: Meta,
    *,
    status: RunStatus,
    reason: str,
    final: FinalMeta | None,
    reached: ReachedMeta,
    error: ErrorMeta | None,
    counts: CountsMeta | None,
    settle: SettleMeta | None,
    timing: dict[str, Any],
    clipped: tuple[int, int],
    rt: dict[str, Any],
    board_counts: dict[str, int],
    outputs_zeroed: bool,
    problems: list[str],
    pacing: PacingMeta | None = None,
) -> Meta:
    """The record at the end: `meta` with the outcome filled in (a new dict).

    `timing` adds the loop's counts and `runner.stats`'s figures (`TimingMeta`'s
    end-of-run keys, named there by pattern).
    """
    done = meta.copy()
    done["status"] = status
    done["reason"] = reason
    if final is not None:
        done["final"] = final
    done["reached"] = reached
    if error is not None:
        done["error_pu"] = error
    if counts is not None:
        done["error_counts"] = counts
    if settle is not None:
        done["settle"] = settle
    done["timing"] = cast(TimingMeta, meta["timing"] | timing)
    done["clipped_samples"] = {"theta": clipped[0], "xoa": clipped[1], "total": sum(clipped)}
    done["rt"] = rt
    done["board_counts"] = board_counts
    done["outputs_zeroed"] = outputs_zeroed
    done["problems"] = problems
    if pacing is not None:
        done["pacing"] = pacing
    done["times"] = meta["times"] | {"ended": now_iso()}
    return done


def unfinished_meta(meta: Meta, reason: str) -> Meta:
    """The end of a record whose run left before its outcome was assembled (an exception
    nothing turned into one): `failed`, why, when; the rest as when the run started, so
    the outputs are not claimed zeroed."""
    done = meta.copy()
    done["status"] = RunStatus.FAILED
    done["reason"] = reason
    done["times"] = meta["times"] | {"ended": now_iso()}
    return done
