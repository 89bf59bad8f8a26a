"""The simulated board's faults (`fault=KIND&at=SECONDS`), each at its time."""

from __future__ import annotations

import pytest

from prctl.boards import open_board
from prctl.boards.sim.board import SimBoard
from prctl.boards.sim.faults import FAULTS
from prctl.clock import VirtualClock
from prctl.config import load_rig
from prctl.errors import BoardError
from tests.sim.faults import FAULT_ENDS, SURVIVED

PERIOD = 0.01


def board_at(url: str, opened: float = 2.0) -> tuple[SimBoard, VirtualClock]:
    clock = VirtualClock(opened)
    board = open_board(url, load_rig("prototype"), clock)
    assert isinstance(board, SimBoard)
    return board, clock


def tick(board: SimBoard, clock: VirtualClock, t: float, dac: tuple[float, float]) -> None:
    clock.sleep_until(t)
    board.read_inputs()
    board.write_outputs(*dac)


def test_every_fault_has_its_end_in_the_run_tests() -> None:
    # a new fault in the table is one entry there, and one here: how a run ends on it
    assert sorted([*(end.fault for end in FAULT_ENDS), *SURVIVED]) == sorted(FAULTS)


def test_the_url_form_lists_the_faults_in_the_tables_order() -> None:
    from prctl.boards.sim.options import FORM

    assert "[&fault=ai-error|ao-error|stuck-pot|runaway|stall[&at=SECONDS]]" in FORM


def test_ai_error_fails_every_read_from_its_time_on() -> None:
    board, clock = board_at("sim://?fault=ai-error&at=0.5")
    clock.sleep_until(2.49)
    board.read_inputs()
    board.write_outputs(0.5, 0.5)
    clock.sleep_until(2.5)
    for _ in range(2):
        with pytest.raises(BoardError, match="ai-error"):
            board.read_inputs()
    board.write_outputs(0.0, 0.0)  # the D/A still works


def test_ao_error_fails_every_write_from_its_time_on_and_zero_too() -> None:
    board, clock = board_at("sim://?fault=ao-error&at=0.3")
    clock.sleep_until(2.29)
    board.write_outputs(0.5, 0.5)
    clock.sleep_until(2.3)
    board.read_inputs()  # the A/D still works
    with pytest.raises(BoardError, match="ao-error"):
        board.write_outputs(0.5, 0.5)
    with pytest.raises(BoardError, match="ao-error"):
        board.zero()
    with pytest.raises(BoardError, match="ao-error"):
        board.close()


def test_a_fault_without_at_starts_when_the_board_opens() -> None:
    board, _ = board_at("sim://?fault=ai-error")
    with pytest.raises(BoardError):
        board.read_inputs()


def test_stuck_pot_freezes_the_position_channels_while_the_rig_moves() -> None:
    board, clock = board_at("sim://?fault=stuck-pot&at=0.2")
    readings = []
    for k in range(60):
        clock.sleep_until(2.0 + k * PERIOD)
        readings.append((k, board.read_inputs(), board.plant.theta))
        board.write_outputs(2.0, 2.0)
    before = [r for r in readings if r[0] < 20]
    after = [r for r in readings if r[0] >= 20]
    assert before[-1][1][1] != before[-5][1][1]  # the pots followed the motion until then
    frozen = after[0][1]
    assert all(r[1][1] == frozen[1] and r[1][3] == frozen[3] for r in after)
    assert all(r[1][0] == r[1][2] == pytest.approx(2.0, abs=0.002) for r in after)
    assert after[-1][2] > after[0][2] + 0.01  # the rig itself kept moving


def test_runaway_drives_theta_past_its_high_travel_limit_against_full_command() -> None:
    board, clock = board_at("sim://?fault=runaway&at=0.5")
    rig = load_rig("prototype")
    for k in range(50):
        tick(board, clock, 2.0 + k * PERIOD, (0.0, 0.0))
    assert board.plant.theta == 0.0  # nothing before its time
    for k in range(50, 300):
        tick(board, clock, 2.0 + k * PERIOD, (-5.0, 0.0))  # the loop fights it at full scale
    assert board.plant.theta > rig.theta.travel[1]


def test_runaway_starts_at_its_time_even_between_calls() -> None:
    early, clock_early = board_at("sim://?fault=runaway&at=0.5")
    late, clock_late = board_at("sim://?fault=runaway&at=0.5")
    clock_early.sleep_until(3.0)
    early.read_inputs()
    for t in (2.2, 2.6, 3.0):  # the second board is called in between
        clock_late.sleep_until(t)
        late.read_inputs()
    assert late.plant.theta == early.plant.theta > 0.0


def test_stall_makes_one_call_take_30_ms_on_the_clock_once() -> None:
    board, clock = board_at("sim://?fault=stall&at=0.1")
    clock.sleep_until(2.09)
    board.read_inputs()
    assert clock.now() == 2.09
    clock.sleep_until(2.1)
    board.write_outputs(0.0, 0.0)
    assert clock.now() == pytest.approx(2.13)
    board.read_inputs()
    board.write_outputs(0.0, 0.0)
    assert clock.now() == pytest.approx(2.13)
