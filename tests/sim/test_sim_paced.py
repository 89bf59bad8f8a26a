"""sim://'s paced playback on its own: what it plays depends on the sample index alone.

The host's polling (often, seldom, after a 150 ms stall) changes only when rows arrive,
never what they hold; faults act at the sample whose board time they are due by; a
stop, and a zero, halt the scan and put 0 V on the D/A.
"""

from __future__ import annotations

import numpy as np
import pytest
from numpy.typing import NDArray

from prctl.boards.paced import PacedRows
from prctl.boards.registry import check_board_url, open_board
from prctl.boards.sim import SimBoard
from prctl.clock import VirtualClock
from prctl.config import RigConfig, load_rig
from prctl.errors import BoardError, BoardUrlError

PERIOD = 0.01


@pytest.fixture(scope="module")
def rig() -> RigConfig:
    return load_rig("prototype")


def table(samples: int = 120) -> NDArray[np.float64]:
    """A brisk push on both axes, then 0 V, ending at 0 V."""
    volts = np.zeros((samples, 2))
    volts[: samples // 2] = (2.5, -2.0)
    volts[samples // 2 : samples - 20] = (-2.5, 2.0)
    return volts


def paced_board(rig: RigConfig, query: str = "") -> tuple[SimBoard, VirtualClock]:
    clock = VirtualClock()
    board = open_board(f"sim://?pacing=board{query}", rig, clock)
    assert isinstance(board, SimBoard)
    return board, clock


def play(
    rig: RigConfig, polls_at: list[float], query: str = ""
) -> tuple[list[PacedRows], SimBoard]:
    """The table played, polled at each board time in `polls_at` (s after the start)."""
    board, clock = paced_board(rig, query)
    clock.sleep_until(0.5)  # the board has been open a while, as after the start pose
    start = clock.now()
    playback = board.start_paced(table(), PERIOD)
    rows = []
    for at in polls_at:
        clock.sleep_until(start + at)
        rows.append(playback.poll())
    return rows, board


def joined(rows: list[PacedRows]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    inputs = np.concatenate([r.inputs for r in rows])
    outputs = np.concatenate([r.outputs for r in rows])
    return inputs, outputs


def every(step: float, until: float = 1.5) -> list[float]:
    return [step * (i + 1) for i in range(int(until / step))]


def test_a_stalled_host_gets_the_same_rows_later(rig: RigConfig) -> None:
    steady, _ = play(rig, every(0.01))
    # polls every 20 ms, but none for 150 ms from 0.30 s on
    stalled_at = [t for t in every(0.02) if not 0.30 < t < 0.45]
    stalled, _ = play(rig, stalled_at)
    for rows in (steady, stalled):
        firsts = [r.first_index for r in rows]
        counts = [len(r) for r in rows]
        # contiguous, no row twice, every sample of the table once
        assert firsts == list(np.cumsum([0, *counts[:-1]]))
        assert sum(counts) == len(table())
    assert max(len(r) for r in stalled) >= 15  # the stall's rows came in one poll
    a_in, a_out = joined(steady)
    b_in, b_out = joined(stalled)
    np.testing.assert_array_equal(a_out, table())
    np.testing.assert_array_equal(b_out, table())
    np.testing.assert_array_equal(a_in, b_in)
    # the pots moved: the plant ran on the samples
    assert np.ptp(a_in[:, 1]) > 0.1 and np.ptp(a_in[:, 3]) > 0.1
    # the loop-back channels read the D/A's previous sample, as a read before a write
    np.testing.assert_allclose(a_in[1:, 0], table()[:-1, 0], atol=0.01)


def test_the_playback_finishes_once_every_row_was_returned(rig: RigConfig) -> None:
    board, clock = paced_board(rig)
    playback = board.start_paced(table(10), PERIOD)
    assert playback.rate_hz == pytest.approx(1 / PERIOD)
    clock.sleep_until(clock.now() + 1.0)
    assert not playback.finished  # played, but not yet polled
    assert len(playback.poll()) == 10
    assert playback.finished
    assert len(playback.poll()) == 0


def test_single_point_io_is_refused_while_the_table_plays(rig: RigConfig) -> None:
    board, clock = paced_board(rig)
    playback = board.start_paced(table(), PERIOD)
    clock.sleep_until(clock.now() + 0.2)
    with pytest.raises(BoardError, match="while a paced playback plays"):
        board.read_inputs()
    with pytest.raises(BoardError, match="while a paced playback plays"):
        board.write_outputs(1.0, 1.0)
    with pytest.raises(BoardError, match="while a paced playback plays"):
        board.start_paced(table(), PERIOD)
    playback.stop()
    v0, _, v2, _ = board.read_inputs()
    assert (v0, v2) == (0.0, 0.0)  # the stop put 0 V on the D/A mid-table


def test_zero_stops_a_playing_table(rig: RigConfig) -> None:
    board, clock = paced_board(rig)
    board.start_paced(table(), PERIOD)
    clock.sleep_until(clock.now() + 0.2)
    board.zero()
    v0, _, v2, _ = board.read_inputs()
    assert (v0, v2) == (0.0, 0.0)


def test_an_a_d_fault_returns_the_rows_before_it_then_raises(rig: RigConfig) -> None:
    # the table starts 0.5 s after the board opened: the fault is due at its sample 21
    board, clock = paced_board(rig, "&fault=ai-error&at=0.705")
    clock.sleep_until(0.5)
    playback = board.start_paced(table(), PERIOD)
    clock.sleep_until(1.0)
    rows = playback.poll()
    assert (rows.first_index, len(rows)) == (0, 21)
    with pytest.raises(BoardError, match="the A/D read failed"):
        playback.poll()
    assert not playback.finished
    playback.stop()  # the D/A still takes its 0 V (the A/D fails every read from now on)


def test_a_d_a_fault_fails_the_stop_too(rig: RigConfig) -> None:
    board, clock = paced_board(rig, "&fault=ao-error&at=0.305")
    playback = board.start_paced(table(), PERIOD)
    clock.sleep_until(clock.now() + 0.5)
    assert len(playback.poll()) == 31
    with pytest.raises(BoardError, match="the D/A write failed"):
        playback.poll()
    with pytest.raises(BoardError, match="the D/A write failed"):
        playback.stop()


def test_stuck_pots_freeze_at_their_sample(rig: RigConfig) -> None:
    rows, _ = play(rig, every(0.01), query="&fault=stuck-pot&at=0.805")
    inputs, _ = joined(rows)
    frozen = inputs[31:, (1, 3)]  # the first sample due after 0.805 s is sample 31
    assert np.all(frozen == frozen[0])
    assert np.ptp(inputs[:31, 1]) > 0 and inputs[30, 1] != inputs[31, 1]


def test_the_url_says_whether_the_simulator_has_a_pacer(rig: RigConfig) -> None:
    plain = open_board("sim://", rig, VirtualClock())
    refusal = plain.pacing_refusal(PERIOD, 100)
    assert refusal is not None and "sim://?pacing=board" in refusal
    with pytest.raises(BoardError, match="no pacer"):
        plain.start_paced(table(), PERIOD)
    board, _ = paced_board(rig)
    assert board.pacing_refusal(PERIOD, 100) is None
    with pytest.raises(BoardUrlError, match="pacing must be host or board"):
        check_board_url("sim://?pacing=fast", rig)
