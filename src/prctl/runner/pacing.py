"""Who keeps the time of a run: the board (the table played on its own clock) or the host.

Decided once the board is open and the table planned, before anything moves, so that a
refusal moves nothing. PID stays on the host: each of its outputs depends on the latest
reading, and a queued output stream would add a latency the host cannot see.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from prctl.boards.base import Board
from prctl.errors import ConfigError
from prctl.records.schema import Mode, Pacing, PacingMeta

#: why `--mode pid` cannot be board-paced (the refusal names it)
PID_ON_HOST = (
    "pid mode is host-paced only: each output depends on the latest reading, and a board "
    "playing a queued table would add a latency the host cannot see"
)


#: why a run whose law reacts to its readings (identify's excitation) stays on the host
REACTIVE_ON_HOST = (
    "the identification experiment is host-paced only: its excitation decides each "
    "output from the latest reading"
)


@dataclass(frozen=True)
class PacingChoice:
    used: Literal["board", "host"]
    requested: Pacing
    why: str

    def as_meta(self) -> PacingMeta:
        return {"used": self.used, "requested": self.requested, "why": self.why}


def pid_refusal(requested: Pacing, mode: Mode) -> str | None:
    """Why `requested` pacing cannot play `mode` (None: it can, or auto will choose)."""
    if mode == "pid" and requested == "board":
        return f"--pacing board with --mode pid: {PID_ON_HOST}; use --pacing host or auto"
    return None


def choose_pacing(
    requested: Pacing,
    mode: Mode,
    board: Board,
    period_s: float,
    samples: int,
    *,
    reacts: str | None = None,
) -> PacingChoice:
    """The pacing a run uses; `ConfigError` (exit 2, nothing moved) when `board` pacing
    was asked for and cannot be had. `reacts`: why the run's own law must stay on the
    host, when it decides its outputs from its readings."""
    refused = pid_refusal(requested, mode)
    if refused is not None:
        raise ConfigError(refused)
    if requested == "host":
        return PacingChoice("host", requested, "--pacing host")
    on_host = PID_ON_HOST if mode == "pid" else reacts
    if on_host is not None:
        if requested == "board":
            raise ConfigError(f"--pacing board: {on_host}; use --pacing host or auto")
        return PacingChoice("host", requested, on_host)
    cannot = board.pacing_refusal(period_s, samples)
    if cannot is None:
        why = "--pacing board" if requested == "board" else "the board can pace"
        return PacingChoice("board", requested, why)
    if requested == "board":
        raise ConfigError(f"--pacing board: {cannot}; use --pacing host or auto")
    return PacingChoice("host", requested, f"the board cannot pace: {cannot}")
