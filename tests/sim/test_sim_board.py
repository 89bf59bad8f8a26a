"""The simulated board: converters, wiring, noise, the plant following the clock."""

from __future__ import annotations

import functools
import statistics

import pytest

from prctl.boards import open_board
from prctl.boards.sim.board import SimBoard
from prctl.clock import VirtualClock
from prctl.config import RigConfig, load_rig
from prctl.errors import BoardError
from prctl.plan.moveplan import home_pose, plan_table
from prctl.plant import simulate_dac

LSB = 10.0 / 4096  # the shipped rigs' 12-bit converters over +-5 V
INCH = 0.0254


@functools.cache
def prototype() -> RigConfig:
    return load_rig("prototype")


def sim(url: str = "sim://", *, rig: RigConfig | None = None, start: float = 0.0) -> SimBoard:
    board = open_board(url, rig or prototype(), VirtualClock(start))
    assert isinstance(board, SimBoard)
    return board


def clock_of(board: SimBoard) -> VirtualClock:
    clock = board._clock
    assert isinstance(clock, VirtualClock)
    return clock


def test_info_describes_the_simulated_rig() -> None:
    info = sim("sim://?seed=7").info
    assert info.backend == "sim"
    assert info.product == "simulated PR rig (prototype)"
    assert info.serial == "sim-seed-7"
    assert (info.ai_channels, info.ao_channels) == (4, 2)
    assert info.ai_range_v == info.ao_range_v == (-5.0, 5.0)
    assert info.ai_bits == info.ao_bits == 12


def test_at_home_every_channel_reads_zero() -> None:
    assert sim().read_inputs() == (0.0, 0.0, 0.0, 0.0)


def test_the_loop_back_channels_read_the_quantised_d_a_outputs() -> None:
    board = sim()
    board.write_outputs(1.2345, -0.3)
    ai0, _, ai2, _ = board.read_inputs()
    for read, written in ((ai0, 1.2345), (ai2, -0.3)):
        assert abs(read - written) <= LSB / 2
        assert ((read + 5.0) / LSB).is_integer()


def test_d_a_values_are_clamped_to_the_d_a_range() -> None:
    board = sim()
    board.write_outputs(7.5, -12.0)
    ai0, _, ai2, _ = board.read_inputs()
    assert (ai0, ai2) == (5.0 - LSB, -5.0)


def test_the_motors_see_the_quantised_outputs_through_the_amplifier() -> None:
    """A D/A value between the break-away codes: the plant sees the rounded one."""
    rig = prototype()
    m = rig.theta.motor
    breakaway_dac = m.Ts * m.R / m.Kt / rig.daq.amp_gain
    code_below = (breakaway_dac + 5.0) // LSB * LSB - 5.0  # the last code that cannot move it
    for dac, moves in ((code_below + 0.4 * LSB, False), (code_below + 1.6 * LSB, True)):
        board = sim()
        board.write_outputs(dac, 0.0)
        clock_of(board).sleep_until(0.5)
        board.read_inputs()
        assert (board.plant.theta != 0.0) is moves


def test_potentiometers_read_the_joints_through_gain_and_offset() -> None:
    rig = prototype()
    board = sim("sim://?theta=0.5&xoa=3.4")
    _, ai1, _, ai3 = board.read_inputs()
    assert ai1 == pytest.approx(0.5 / rig.theta.sensor_gain, abs=LSB / 2)
    expected_xoa_v = (3.4 * INCH - rig.xoa.sensor_offset) / rig.xoa.sensor_gain
    assert ai3 == pytest.approx(expected_xoa_v, abs=LSB / 2)
    assert ai3 > 0.0  # xoa above home


def test_a_start_pose_may_carry_units() -> None:
    board = sim("sim://?theta=-10deg&xoa=86mm")
    assert board.plant.theta == pytest.approx(-0.174533, abs=1e-6)
    assert board.plant.xoa == pytest.approx(0.086)


def test_potentiometer_volts_beyond_the_a_d_range_read_at_its_ends() -> None:
    base = prototype()
    narrow = base.model_copy(update={"theta": base.theta.model_copy(update={"sensor_gain": 0.1})})
    _, ai1, _, _ = sim("sim://?theta=0.9", rig=narrow).read_inputs()
    assert ai1 == 5.0 - LSB
    _, ai1, _, _ = sim("sim://?theta=-0.9", rig=narrow).read_inputs()
    assert ai1 == -5.0


def pot_samples(url: str, n: int = 400) -> list[tuple[float, float]]:
    board = sim(url)
    return [(ai1, ai3) for _, ai1, _, ai3 in (board.read_inputs() for _ in range(n))]


def test_noise_is_seeded() -> None:
    url = "sim://?seed=11&noise=0.01"
    assert pot_samples(url) == pot_samples(url)
    assert pot_samples(url) != pot_samples("sim://?seed=12&noise=0.01")


def test_noise_has_the_standard_deviation_asked_for() -> None:
    samples = pot_samples("sim://?seed=3&noise=0.02", n=4000)
    for channel in zip(*samples, strict=True):
        assert statistics.fmean(channel) == pytest.approx(0.0, abs=0.002)
        assert statistics.stdev(channel) == pytest.approx(0.02, rel=0.05)


def test_without_noise_the_readings_do_not_change() -> None:
    assert len(set(pot_samples("sim://?seed=3"))) == 1


def test_the_plant_only_moves_when_the_clock_does() -> None:
    board = sim()
    board.write_outputs(2.0, 0.0)
    for _ in range(5):
        board.read_inputs()
    assert board.plant.theta == 0.0
    clock_of(board).sleep_until(0.5)
    board.read_inputs()
    assert board.plant.theta > 0.0


@pytest.mark.parametrize(("name", "x_in", "y_in"), [("prototype", 0.1378, 0.1378), ("model", 1, 1)])
def test_a_move_on_the_board_matches_simulate_dac(name: str, x_in: float, y_in: float) -> None:
    """The loop's order per tick (read, then write) on virtual time, against playback."""
    rig = load_rig(name)
    table = plan_table(rig, home_pose(rig), x_in * INCH, y_in * INCH)
    expected = simulate_dac(rig, home_pose(rig), table.theta.dac, table.xoa.dac, settle_ticks=10)
    # opened off the period grid: the first command that moves anything aligns it
    board = sim(rig=rig, start=0.0042)
    clock = clock_of(board)
    t0 = clock.now() + 0.3
    commands = [*zip(table.theta.dac, table.xoa.dac, strict=True), *[(0.0, 0.0)] * 10]
    for k, (dac_theta, dac_xoa) in enumerate(commands):
        clock.sleep_until(t0 + k * rig.control.period)
        _, ai1, _, ai3 = board.read_inputs()
        assert board.plant.theta == expected.theta[k]
        assert board.plant.xoa == expected.xoa[k]
        assert ai1 == pytest.approx(expected.theta[k] / rig.theta.sensor_gain, abs=LSB / 2)
        xoa_v = (expected.xoa[k] - rig.xoa.sensor_offset) / rig.xoa.sensor_gain
        assert ai3 == pytest.approx(xoa_v, abs=LSB / 2)
        board.write_outputs(dac_theta, dac_xoa)
    clock.sleep_until(t0 + len(commands) * rig.control.period)
    board.read_inputs()
    assert (board.plant.theta, board.plant.xoa) == (expected.theta[-1], expected.xoa[-1])


def test_reads_near_a_tick_land_on_it() -> None:
    """A real loop's jitter: a call within half a period of a tick sees that tick."""
    exact, jittered = sim(), sim()
    exact.write_outputs(2.0, 1.0)
    jittered.write_outputs(2.0, 1.0)
    for tick, jitter in ((1, 0.0004), (1, 0.0046), (2, -0.0003), (3, 0.0002), (5, -0.0049)):
        clock_of(exact).sleep_until(tick * 0.01)
        clock_of(jittered).sleep_until(tick * 0.01 + jitter)
        exact.read_inputs()
        jittered.read_inputs()
        assert jittered.plant.theta == exact.plant.theta > 0.0


def test_close_zeroes_the_outputs_and_ends_the_board() -> None:
    board = sim()
    board.write_outputs(2.0, 2.0)
    board.close()
    assert board._motor_volts == (0.0, 0.0)
    board.close()  # closing twice is harmless
    with pytest.raises(BoardError, match="closed"):
        board.read_inputs()


def test_non_finite_d_a_values_are_refused() -> None:
    with pytest.raises(BoardError, match="finite"):
        sim().write_outputs(float("nan"), 0.0)
