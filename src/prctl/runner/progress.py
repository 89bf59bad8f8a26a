"""A snapshot of a move for a view or a service: immutable, safe to hand to any thread."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import Any

from prctl.records.writer import json_ready

NAN = float("nan")


@dataclass(frozen=True)
class Progress:
    """Where the move is. `stage`: start, planned, move, settle, done."""

    stage: str
    tick: int = 0
    ticks: int = 0
    t_s: float = 0.0
    theta_rad: float = NAN
    xoa_m: float = NAN
    theta_sp_rad: float = NAN
    xoa_sp_m: float = NAN
    ao0_v: float = NAN
    ao1_v: float = NAN
    lateness_max_s: float = 0.0
    overruns: int = 0
    run_dir: str | None = None
    status: str | None = None

    @property
    def fraction(self) -> float:
        return 0.0 if self.ticks == 0 else min(1.0, (self.tick + 1) / self.ticks)


#: called from the loop's thread: it must only store the snapshot (or similar)
ProgressCallback = Callable[[Progress], None]


def progress_fields(progress: Progress) -> dict[str, Any]:
    fields: dict[str, Any] = json_ready(asdict(progress))
    return fields


def progress_from_fields(fields: dict[str, Any]) -> Progress:
    """The inverse of `progress_fields` (null back to NaN); unknown keys are ignored."""
    known: dict[str, Any] = {}
    for name, spec in Progress.__dataclass_fields__.items():
        if name in fields:
            value = fields[name]
            is_float = isinstance(spec.default, float)
            known[name] = float("nan") if value is None and is_float else value
    return Progress(**known)
