"""The controller's replies as types, each with the JSON the API puts on the wire.

The controller builds these and the handlers encode them, so a field's name is
written once and mypy checks every producer. `to_json` keeps the wire's key order
and shape as clients and `prctl status` read them; the run records inside (`last`,
`progress`) stay the records package's dicts.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal, Protocol

from prctl.records.schema import Mode
from prctl.runner import Target

#: what the service does, as `status` says it
State = Literal["idle", "moving", "zeroing"]


class Reply(Protocol):
    def to_json(self) -> dict[str, Any]: ...


@dataclass(frozen=True)
class Runs:
    """The latest run records of the rig, newest first."""

    runs: list[dict[str, Any]]

    def to_json(self) -> dict[str, Any]:
        return {"runs": self.runs}


@dataclass(frozen=True)
class Started:
    """A move's answer once its first tick ran."""

    run_dir: str

    def to_json(self) -> dict[str, Any]:
        return {"state": "started", "run_dir": self.run_dir}


@dataclass(frozen=True)
class Zeroed:
    """A zero job's answer: the outputs are at 0 V."""

    def to_json(self) -> dict[str, Any]:
        return {"zeroed": True}


@dataclass(frozen=True)
class Aborting:
    """The running move was asked to abort; it ends on the control thread."""

    #: None while the move is still measuring its start pose
    run_dir: str | None

    def to_json(self) -> dict[str, Any]:
        return {"aborting": True, "run_dir": self.run_dir}


@dataclass(frozen=True)
class IdleInputs:
    """The latest idle read of the board, and the pose it shows."""

    age_s: float
    ai_v: list[float]
    theta_rad: float
    xoa_m: float

    def to_json(self) -> dict[str, Any]:
        return {
            "age_s": self.age_s,
            "ai_v": self.ai_v,
            "theta_rad": self.theta_rad,
            "xoa_m": self.xoa_m,
        }


@dataclass(frozen=True)
class MoveStatus:
    """The running move, as `status` shows it."""

    run_dir: str | None
    label: str
    target: Target
    mode: Mode
    aborting: bool
    #: the loop's latest snapshot, as the records package writes it
    progress: dict[str, Any] | None

    def to_json(self) -> dict[str, Any]:
        return {
            "run_dir": self.run_dir,
            "label": self.label,
            "target": {"x_m": self.target.x_m, "y_m": self.target.y_m},
            "mode": self.mode,
            "aborting": self.aborting,
            "progress": self.progress,
        }


@dataclass(frozen=True)
class Status:
    """The `status` reply: what the service does, and the rig's state."""

    state: State
    stopping: bool
    rig: str
    #: the rig's config file, so a client given only the socket reads the same default move
    rig_source: str
    board: str
    board_error: str | None
    #: only while idle: the control thread reads the board only then
    inputs: IdleInputs | None
    #: the last finished move's outcome, as the records package writes it
    last: dict[str, Any] | None
    #: only while moving (the key is absent otherwise)
    move: MoveStatus | None = None

    def to_json(self) -> dict[str, Any]:
        reply: dict[str, Any] = {
            "state": self.state,
            "stopping": self.stopping,
            "rig": self.rig,
            "rig_source": self.rig_source,
            "board": self.board,
            "board_error": self.board_error,
            "inputs": None if self.inputs is None else self.inputs.to_json(),
            "last": self.last,
        }
        if self.move is not None:
            reply["move"] = self.move.to_json()
        return reply


@dataclass(frozen=True)
class Forwarded:
    """A reply the loop process built, passed on by the API process as it came."""

    fields: dict[str, Any]

    def to_json(self) -> dict[str, Any]:
        return self.fields
