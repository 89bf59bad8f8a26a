"""Requests to replies: the values checked here, the work left to the backend.

The backend is the controller itself (in one process, as the tests drive it) or, in
`prctl serve`, the API process's link to the loop process (`api_process.LoopLink`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Protocol

from prctl.config import RigConfig
from prctl.errors import ApiErrorCode, ConfigError
from prctl.records.listing import recent_runs
from prctl.records.schema import Mode
from prctl.runner import Target
from prctl.service.controller import MoveSettings
from prctl.service.protocol import (
    AbortRequest,
    MoveRequest,
    Request,
    RequestError,
    RunsRequest,
    StatusRequest,
    ZeroRequest,
    ok,
)
from prctl.service.replies import Reply, Runs
from prctl.units import cli_quantity

#: longest move a request may ask for: the sample buffer is sized by it before the move
MAX_MOVE_TIME_S = 60.0


class Backend(Protocol):
    """What the handlers ask of the board's owner."""

    @property
    def rig(self) -> RigConfig: ...

    @property
    def settings(self) -> MoveSettings: ...

    def move(self, target: Target, mode: Mode, move_time: float | None, label: str) -> Reply: ...

    def zero(self) -> Reply: ...

    def abort(self, reason: str) -> Reply: ...

    def status(self) -> Reply: ...


class Handlers:
    """The `ApiServer` handler of a service; runs on the API's connection threads."""

    def __init__(self, controller: Backend) -> None:
        self._controller = controller

    def __call__(self, request: Request) -> bytes:
        return ok(**self._answer(request).to_json())

    def _answer(self, request: Request) -> Reply:
        controller = self._controller
        if isinstance(request, MoveRequest):
            target, move_time = parse_move(request)
            label = f"x={request.x}, y={request.y}"
            return controller.move(target, request.mode, move_time, label)
        if isinstance(request, StatusRequest):
            return controller.status()
        if isinstance(request, AbortRequest):
            return controller.abort("abort requested over the API")
        if isinstance(request, ZeroRequest):
            return controller.zero()
        if isinstance(request, RunsRequest):
            settings = controller.settings
            return Runs(recent_runs(Path(settings.runs_dir), controller.rig.name, request.limit))
        raise RequestError(ApiErrorCode.BAD_REQUEST, f"unknown request {request!r}")


def parse_move(request: MoveRequest) -> tuple[Target, float | None]:
    """The target (m) and move time (s) of a move request, as the command line reads them."""
    try:
        x = cli_quantity(request.x, bare_unit="in", si_unit="m", option="x")
        y = cli_quantity(request.y, bare_unit="in", si_unit="m", option="y")
        move_time = None
        if request.move_time is not None:
            move_time = cli_quantity(
                request.move_time, bare_unit="s", si_unit="s", option="move_time"
            )
    except ConfigError as exc:
        raise RequestError(ApiErrorCode.BAD_REQUEST, str(exc)) from None
    if move_time is not None and not 0 < move_time <= MAX_MOVE_TIME_S:
        raise RequestError(
            ApiErrorCode.BAD_REQUEST,
            f"move_time: {request.move_time!r} is outside (0, {MAX_MOVE_TIME_S:g} s]",
        )
    return Target(x, y), move_time
