"""The contract every board backend keeps (`prctl.boards.base.Board`, and the package's
names `prctl.boards.backend.Backend` lists), as pytest tests.

A backend binds it with one small module that star-imports these tests and defines a
`board_factory` fixture returning a `BoardFactory`:

    import prctl.boards.sim
    from tests.contract_suite import *  # noqa: F403
    from tests.contract_suite import BoardFactory

    @pytest.fixture
    def board_factory() -> BoardFactory:
        return BoardFactory(
            url="sim://?seed=1",
            backend=prctl.boards.sim,
            rig=load_rig("prototype"),
            refused_url="sim://?noise=2",
            applied=...,
        )

`backend` is the package itself, so that mypy holds it to the `Backend` protocol.
`applied` observes the D/A volts the device holds from outside the board's own API
(the loop-back channels, the device's log), and must work after `close`.
Bindings: tests/sim/test_contract_sim.py, tests/protocol/test_contract_uldaq.py (in a
child, through tests/protocol/uldaq_contract_child.py), tests/protocol/test_contract_serial.py,
and tests/unit/test_contract_toy.py for the throwaway backend the tests register.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import pytest
from numpy.typing import NDArray

from prctl.boards import Board, open_board, parse_board_url, registry
from prctl.boards.backend import Backend, Capabilities
from prctl.boards.paced import PacedPlayback, PacedRows
from prctl.clock import Clock, VirtualClock
from prctl.config import RigConfig
from prctl.errors import BoardError, BoardUrlError


@dataclass
class BoardFactory:
    """How the contract opens a backend's board and observes its outputs."""

    url: str
    #: the package behind the URL's scheme
    backend: Backend
    rig: RigConfig
    #: a URL of the scheme, with known options only, that the backend's `check_url`
    #: refuses (as `check-config` and `run` then do before opening anything)
    refused_url: str
    #: the (ao0, ao1) volts the device holds now, observed outside the board's API
    applied: Callable[[Board], tuple[float, float]]
    #: how closely `applied` reproduces a written value (D/A and A/D resolution, noise)
    tolerance_v: float = 1e-6
    clock: Clock = field(default_factory=VirtualClock)
    #: a URL of the scheme whose board plays a table on its own clock (`prctl.boards.paced`);
    #: None for a backend that cannot, whose boards must then refuse pacing with a reason.
    #: The paced tests poll on `clock`: a device on the wall clock gives a MonotonicClock.
    paced_url: str | None = None

    def open(self, url: str | None = None) -> Board:
        return open_board(url or self.url, self.rig, self.clock)

    def assert_applied(self, board: Board, expected: tuple[float, float]) -> None:
        assert self.applied(board) == pytest.approx(expected, abs=self.tolerance_v)


def test_info_is_sane(board_factory: BoardFactory) -> None:
    daq = board_factory.rig.daq
    with board_factory.open() as board:
        info = board.info
    assert info.backend == parse_board_url(board_factory.url).scheme
    assert (info.ai_channels, info.ao_channels) == (4, 2)
    assert info.ai_range_v == daq.ai_range
    assert info.ao_range_v == daq.ao_range
    assert 8 <= info.ai_bits <= 24
    assert 8 <= info.ao_bits <= 24
    assert info.product
    assert info.serial
    assert info.product in info.describe()


def test_read_inputs_gives_four_volts_in_the_ai_range(board_factory: BoardFactory) -> None:
    low, high = board_factory.rig.daq.ai_range
    with board_factory.open() as board:
        for _ in range(3):
            volts = board.read_inputs()
            assert len(volts) == 4
            for v in volts:
                assert isinstance(v, float)
                assert math.isfinite(v)
                assert low <= v <= high


def test_write_outputs_reaches_both_outputs(board_factory: BoardFactory) -> None:
    with board_factory.open() as board:
        board.write_outputs(1.25, -0.5)
        board_factory.assert_applied(board, (1.25, -0.5))
        board.write_outputs(-2.0, 3.5)
        board_factory.assert_applied(board, (-2.0, 3.5))


def test_write_outputs_clamps_to_the_rigs_da_range(board_factory: BoardFactory) -> None:
    low, high = board_factory.rig.daq.ao_range
    with board_factory.open() as board:
        board.write_outputs(high + 3.0, low - 4.0)
        board_factory.assert_applied(board, (high, low))
        board.write_outputs(low - 0.001, high + 100.0)
        board_factory.assert_applied(board, (low, high))


@pytest.mark.parametrize("bad", [math.nan, math.inf])
def test_a_non_finite_command_is_refused(board_factory: BoardFactory, bad: float) -> None:
    with board_factory.open() as board:
        board.write_outputs(1.0, -1.0)
        with pytest.raises(BoardError, match="finite"):
            board.write_outputs(0.5, bad)
        # it never reaches the device: the outputs hold the last command, or 0 V if the
        # backend zeroed on the fault (the caller zeroes on any BoardError anyway)
        held = board_factory.applied(board)
        assert held in [
            pytest.approx(p, abs=board_factory.tolerance_v) for p in ((1.0, -1.0), (0.0, 0.0))
        ]


def test_zero_gives_0v_on_both_outputs(board_factory: BoardFactory) -> None:
    with board_factory.open() as board:
        board.write_outputs(2.0, -3.0)
        board_factory.assert_applied(board, (2.0, -3.0))
        board.zero()
        board_factory.assert_applied(board, (0.0, 0.0))


def test_close_zeroes_first_and_is_idempotent(board_factory: BoardFactory) -> None:
    board = board_factory.open()
    board.write_outputs(2.0, -3.0)
    board.close()
    board_factory.assert_applied(board, (0.0, 0.0))
    board.close()
    board_factory.assert_applied(board, (0.0, 0.0))


def test_the_context_manager_closes_on_an_exception(board_factory: BoardFactory) -> None:
    with pytest.raises(RuntimeError, match="mid-move"), board_factory.open() as board:
        board.write_outputs(-2.5, 4.0)
        raise RuntimeError("mid-move")
    board_factory.assert_applied(board, (0.0, 0.0))
    with pytest.raises(BoardError, match="closed"):
        board.read_inputs()


USES: dict[str, Callable[[Board], object]] = {
    "read_inputs": lambda board: board.read_inputs(),
    "write_outputs": lambda board: board.write_outputs(1.0, 1.0),
    "zero": lambda board: board.zero(),
}


@pytest.mark.parametrize("use", sorted(USES))
def test_use_after_close_raises_board_error(board_factory: BoardFactory, use: str) -> None:
    board = board_factory.open()
    board.close()
    with pytest.raises(BoardError, match="closed"):
        USES[use](board)
    board_factory.assert_applied(board, (0.0, 0.0))


def test_an_unknown_option_is_refused_with_the_form(board_factory: BoardFactory) -> None:
    joiner = "&" if "?" in board_factory.url else "?"
    url = f"{board_factory.url}{joiner}no-such-option=1"
    with pytest.raises(BoardUrlError) as refused:
        board_factory.open(url)
    assert "'no-such-option'" in str(refused.value)
    assert board_factory.backend.FORM in str(refused.value)


def test_the_registry_finds_the_package_by_its_scheme(board_factory: BoardFactory) -> None:
    assert registry.backend(parse_board_url(board_factory.url).scheme) is board_factory.backend
    assert isinstance(board_factory.backend.CAPABILITIES, Capabilities)
    assert registry.capabilities(board_factory.url) is board_factory.backend.CAPABILITIES


def test_the_url_is_checked_without_opening_and_a_bad_one_refused(
    board_factory: BoardFactory,
) -> None:
    url = registry.check_board_url(board_factory.url, board_factory.rig)
    assert url == parse_board_url(board_factory.url)
    bad = parse_board_url(board_factory.refused_url)
    assert bad.scheme == url.scheme
    with pytest.raises(BoardUrlError, match=f"board URL '{bad.scheme}://"):
        board_factory.backend.check_url(bad, board_factory.rig)


def test_the_listing_names_the_scheme(board_factory: BoardFactory) -> None:
    scheme = parse_board_url(board_factory.url).scheme
    found = board_factory.backend.discover(board_factory.rig)
    assert found
    for entry in found:
        assert entry.kind == scheme
        assert entry.url is None or entry.url.startswith(f"{scheme}://")
        assert entry.description
        # a URL it lists is one its own check takes, or says why it cannot be used
        if entry.url is not None and entry.problem is None:
            registry.check_board_url(entry.url, board_factory.rig)


# The paced part: run against every backend that offers paced playback (`paced_url`);
# a backend that does not must refuse it, saying why.


def paced_table(rig: RigConfig, samples: int = 40) -> NDArray[np.float64]:
    """A table inside the rig's D/A range, ending with two 0 V samples."""
    low, high = rig.daq.ao_range
    ramp = np.linspace(0.0, 1.0, samples - 2)
    volts = np.zeros((samples, 2))
    volts[:-2, 0] = ramp * high * 0.5
    volts[:-2, 1] = ramp * low * 0.5
    return volts


def poll_all(clock: Clock, playback: PacedPlayback, limit_s: float = 30.0) -> list[PacedRows]:
    """Every poll until the playback has finished (one every 10 ms of `clock`)."""
    polls: list[PacedRows] = []
    deadline = time.monotonic() + limit_s
    while not playback.finished:
        assert time.monotonic() < deadline, "the paced playback did not finish"
        clock.sleep_until(clock.now() + 0.01)
        polls.append(playback.poll())
    return polls


def test_a_board_that_cannot_pace_says_why(board_factory: BoardFactory) -> None:
    period = board_factory.rig.control.period
    with board_factory.open() as board:
        refusal = board.pacing_refusal(period, 100)
        if board_factory.paced_url is None:
            assert isinstance(refusal, str) and refusal.strip()
            with pytest.raises(BoardError):
                board.start_paced(paced_table(board_factory.rig), period)
            board_factory.assert_applied(board, (0.0, 0.0))
    found = board_factory.backend.discover(board_factory.rig)
    for entry in found:
        assert entry.cannot_pace is None or entry.cannot_pace.strip()
    if board_factory.paced_url is None:
        assert all(entry.cannot_pace for entry in found)


def test_a_paced_board_plays_the_whole_table_and_ends_at_0v(board_factory: BoardFactory) -> None:
    url, rig = board_factory.paced_url, board_factory.rig
    if url is None:
        assert board_factory.backend.CAPABILITIES.pacing is False
        return
    assert board_factory.backend.CAPABILITIES.pacing is True
    table = paced_table(rig)
    period = rig.control.period
    with board_factory.open(url) as board:
        assert board.pacing_refusal(period, len(table)) is None
        playback = board.start_paced(table, period)
        assert playback.rate_hz == pytest.approx(1.0 / period, rel=1e-3)
        polls = poll_all(board_factory.clock, playback)
        firsts = [rows.first_index for rows in polls if len(rows)]
        counts = [len(rows) for rows in polls if len(rows)]
        assert firsts == [sum(counts[:i]) for i in range(len(counts))]  # contiguous, once
        assert sum(counts) == len(table)
        inputs = np.concatenate([rows.inputs for rows in polls])
        outputs = np.concatenate([rows.outputs for rows in polls])
        assert inputs.shape == (len(table), 4) and outputs.shape == (len(table), 2)
        low, high = rig.daq.ai_range
        assert np.all(np.isfinite(inputs)) and np.all((inputs >= low) & (inputs <= high))
        np.testing.assert_allclose(outputs, table, atol=board_factory.tolerance_v)
        playback.stop()
        board_factory.assert_applied(board, (0.0, 0.0))


def test_a_paced_table_stopped_midway_is_at_0v_at_once(board_factory: BoardFactory) -> None:
    url, rig = board_factory.paced_url, board_factory.rig
    if url is None:
        assert board_factory.backend.CAPABILITIES.pacing is False
        return
    period = rig.control.period
    table = paced_table(rig, 400)
    with board_factory.open(url) as board:
        playback = board.start_paced(table, period)
        clock = board_factory.clock
        clock.sleep_until(clock.now() + 20 * period)
        playback.poll()
        playback.stop()
        board_factory.assert_applied(board, (0.0, 0.0))
        playback.stop()  # idempotent
        board_factory.assert_applied(board, (0.0, 0.0))
        assert not playback.finished
        # a table that does not end at 0 V is no table to leave a board alone with
        with pytest.raises(BoardError, match="0 V"):
            board.start_paced(table[:-2], period)


def test_closing_a_playing_board_leaves_0v(board_factory: BoardFactory) -> None:
    url, rig = board_factory.paced_url, board_factory.rig
    if url is None:
        assert board_factory.backend.CAPABILITIES.pacing is False
        return
    board = board_factory.open(url)
    board.start_paced(paced_table(rig, 400), rig.control.period)
    clock = board_factory.clock
    clock.sleep_until(clock.now() + 10 * rig.control.period)
    board.close()
    board_factory.assert_applied(board, (0.0, 0.0))
