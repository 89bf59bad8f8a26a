"""Requests to replies: the values checked here, the work left to the controller."""

from __future__ import annotations

from pathlib import Path

from prctl.config import MAX_MOVE_TIME_S
from prctl.errors import ApiErrorCode, ConfigError
from prctl.records.listing import recent_runs
from prctl.runner import Target
from prctl.service.controller import Controller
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


class Handlers:
    """The `ApiServer` handler of a service; runs on the API's connection threads."""

    def __init__(self, controller: Controller) -> None:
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
