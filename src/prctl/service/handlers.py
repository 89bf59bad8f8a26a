"""Requests to replies, in the API process: the values checked here, the work left to
the backend, the API process's link to the loop process (`api_process.LoopLink`, which
imports this module: `Backend` is what the handlers ask of it).
"""

from __future__ import annotations

from pathlib import Path
from typing import Protocol

from prctl.config import RigConfig
from prctl.config_bounds import MAX_MOVE_TIME_S
from prctl.errors import ApiErrorCode, ConfigError
from prctl.records.listing import recent_runs
from prctl.records.schema import Mode, Pacing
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
    quantity_text,
)
from prctl.service.replies import Reply, Runs
from prctl.units import cli_quantity, shown_length, typed_length_unit


class Backend(Protocol):
    """What the handlers ask of the board's owner, across the channel."""

    @property
    def rig(self) -> RigConfig: ...

    @property
    def settings(self) -> MoveSettings: ...

    def move(
        self,
        target: Target,
        mode: Mode,
        move_time: float | None,
        label: str,
        pacing: Pacing = "auto",
    ) -> Reply: ...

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
            label = target_label(target)
            return controller.move(target, request.mode, move_time, label, request.pacing)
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
    x_text, y_text = quantity_text(request.x), quantity_text(request.y)
    try:
        x = cli_quantity(x_text, bare_unit="in", si_unit="m", option="x")
        y = cli_quantity(y_text, bare_unit="in", si_unit="m", option="y")
        move_time = None
        if request.move_time is not None:
            move_time = cli_quantity(
                quantity_text(request.move_time), bare_unit="s", si_unit="s", option="move_time"
            )
    except ConfigError as exc:
        raise RequestError(ApiErrorCode.BAD_REQUEST, str(exc)) from None
    if move_time is not None and not 0 < move_time <= MAX_MOVE_TIME_S:
        raise RequestError(
            ApiErrorCode.BAD_REQUEST,
            f"move_time: {request.move_time!r} is outside (0, {MAX_MOVE_TIME_S:g} s]",
        )
    return Target(x, y, x_text, y_text), move_time


def target_label(target: Target) -> str:
    """The target as `status` and systemd's `STATUS=` show it: in the unit it was given
    in (inches for a bare number), beside SI."""
    unit = typed_length_unit(target.x_text)
    return f"x {shown_length(target.x_m, unit)}, y {shown_length(target.y_m, unit)}"
