"""`sim://` URL options: the plant overlay, the start pose and every refusal."""

from __future__ import annotations

from pathlib import Path

import pytest

from prctl.boards import open_board, parse_board_url
from prctl.boards.sim.board import SimBoard
from prctl.boards.sim.options import FORM
from prctl.clock import VirtualClock
from prctl.config import load_rig
from prctl.errors import BoardUrlError


def sim(url: str) -> SimBoard:
    board = open_board(url, load_rig("prototype"), VirtualClock())
    assert isinstance(board, SimBoard)
    return board


def moves_after(url: str, dac: float) -> bool:
    board = sim(url)
    board.write_outputs(dac, 0.0)
    clock = board._clock
    assert isinstance(clock, VirtualClock)
    clock.sleep_until(0.5)
    board.read_inputs()
    return board.plant.theta != 0.0


def test_a_plant_overlay_changes_the_physics() -> None:
    """0.85 V on the D/A (1.7 V at the motor) is below the shipped theta motor's
    break-away (1.84 V) but above the printed Table C.4 motor's (1.51 V)."""
    assert not moves_after("sim://", 0.85)
    assert moves_after("sim://?plant=prototype-tables", 0.85)


def test_a_plant_overlay_may_be_a_path(tmp_path: Path) -> None:
    overlay = tmp_path / "weak.toml"
    overlay.write_text('[theta.motor]\nTs = "0.15 ozf*in"\nTc = "0.1 ozf*in"\n')
    assert moves_after(f"sim://?plant={overlay}", 0.85)


@pytest.mark.parametrize(
    ("url", "problem"),
    [
        ("sim://?speed=2", "unknown option 'speed'"),
        ("sim://somewhere", "takes no path"),
        ("sim://?seed=", "'seed' has no value"),
        ("sim://?seed=1.5", "seed must be a whole number"),
        ("sim://?seed=-1", "seed must be a whole number from 0 to 18446744073709551615"),
        ("sim://?noise=-0.1", "noise must be from 0 to 1 V"),
        ("sim://?noise=3s", "wrong dimension"),
        ("sim://?noise=nan", "cannot read 'nan'"),
        ("sim://?plant=no-such-plant", "no such plant overlay"),
        ("sim://?theta=2", "start theta = 2 rad is outside the travel limits"),
        ("sim://?xoa=5", "start xoa = 0.127 m is outside the travel limits"),
        ("sim://?xoa=3.3kg", "wrong dimension"),
        ("sim://?fault=meltdown", "unknown fault 'meltdown'"),
        ("sim://?at=1", "'at' needs a fault"),
        ("sim://?fault=stall&at=-1", "at must be at least 0 s"),
        ("sim://?fault=stall&at=soon", "cannot read"),
    ],
)
def test_bad_options_are_refused_with_the_expected_form(url: str, problem: str) -> None:
    with pytest.raises(BoardUrlError) as caught:
        sim(url)
    message = str(caught.value)
    assert problem in message
    assert FORM in message
    assert "\n" not in message


def test_every_option_of_the_form_is_accepted() -> None:
    url = "sim://?seed=4&noise=1mV&plant=prototype-a&theta=0.1&xoa=3.4&fault=stall&at=2"
    assert parse_board_url(url).options["plant"] == "prototype-a"
    board = sim(url)
    assert board.info.serial == "sim-seed-4"
    assert board.plant.theta == pytest.approx(0.1)
