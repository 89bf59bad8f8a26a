"""`toy://`, a throwaway board backend that only the tests register (by one entry in
`prctl.boards.registry.BACKENDS`), to show that a package exposing the registry's names
is all a backend needs: URL checking, `check-config`, `run` and `prctl boards` follow.

Its board is the simulator's plant under another name, so that a move on it can be
played to the end in virtual time; its one option, `start`, is its own.
"""

from __future__ import annotations

from dataclasses import replace

from prctl.boards.backend import Capabilities, FoundBoard
from prctl.boards.base import BoardInfo
from prctl.boards.registry import BoardUrl
from prctl.boards.sim.board import SimBoard
from prctl.boards.sim.options import SimOptions
from prctl.boards.url_options import option_error, quantity, require_values
from prctl.clock import Clock
from prctl.config import RigConfig
from prctl.plan.planner import Pose, travel_problem

FORM = "toy://[?start=ANGLE] (theta at open; a bare number in rad)"
OPTIONS = frozenset({"start"})
CAPABILITIES = Capabilities(simulated=True, follows_clock=True)
DESCRIPTION = "a toy board: the simulator's plant under another scheme"


def _start(url: BoardUrl, rig: RigConfig) -> Pose:
    if url.path:
        raise option_error(url, "toy:// takes no path", FORM)
    require_values(url, FORM)
    text = url.options.get("start", "0")
    theta = quantity(url, "start", text, bare_unit="rad", si_unit="rad", form=FORM)
    pose = Pose(theta=theta, xoa=rig.geometry.xoa_home)
    problem = travel_problem(pose, rig.theta.travel, rig.xoa.travel)
    if problem is not None:
        raise option_error(url, problem, FORM)
    return pose


def check_url(url: BoardUrl, rig: RigConfig) -> None:
    _start(url, rig)


class ToyBoard(SimBoard):
    @property
    def info(self) -> BoardInfo:
        return replace(super().info, backend="toy", product="toy board")


def open_board(url: BoardUrl, rig: RigConfig, clock: Clock) -> ToyBoard:
    options = SimOptions(seed=0, noise=0.0, plant=rig, start=_start(url, rig), fault=None)
    return ToyBoard(rig, clock, options)


def discover(rig: RigConfig) -> list[FoundBoard]:
    return [FoundBoard("toy", "toy://", f"{DESCRIPTION}, for rig {rig.name}")]
