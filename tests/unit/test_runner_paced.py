"""The board-paced player in virtual time: a trip or an abort stops the scan within one
poll, a board that stops sending rows is a fault after control.max_gap, a row the board
skipped is a fault, and each keeps the record up to it with the outputs zeroed."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from numpy.typing import NDArray

from prctl.boards.base import BoardBase, BoardInfo, Inputs
from prctl.boards.paced import PacedPlayback, PacedRows, no_rows
from prctl.boards.registry import open_board
from prctl.clock import VirtualClock
from prctl.config import RigConfig
from prctl.runner import AbortRequest, MoveOptions, Progress, RunResult, run_move
from prctl.runner.paced import POLL_S
from tests.unit.fakemove import THESIS, read_meta, samples


class Spied:
    """A playback that says when it was stopped, and can go silent or skip rows."""

    def __init__(self, inner: PacedPlayback, clock: VirtualClock, board: SpyBoard) -> None:
        self.inner = inner
        self.clock = clock
        self.board = board
        self.rate_hz = inner.rate_hz
        self.next = 0

    def poll(self) -> PacedRows:
        rows = self.inner.poll()
        if self.board.silent_after is not None and rows.first_index >= self.board.silent_after:
            return no_rows(self.next)
        if self.board.skip_at is not None and rows.first_index <= self.board.skip_at < (
            rows.first_index + len(rows)
        ):
            keep = self.board.skip_at - rows.first_index
            rows = PacedRows(rows.first_index, rows.inputs[:keep], rows.outputs[:keep])
        self.next = rows.first_index + len(rows)
        return rows

    @property
    def finished(self) -> bool:
        return self.inner.finished

    def stop(self) -> None:
        self.board.stopped_at.append(self.clock.now())
        self.inner.stop()


class SpyBoard(BoardBase):
    """A `sim://?pacing=board` whose playback is `Spied`."""

    def __init__(self, rig: RigConfig, clock: VirtualClock, query: str = "") -> None:
        self.inner = open_board(f"sim://?pacing=board{query}", rig, clock)
        self.clock = clock
        self.started_at: float | None = None
        self.stopped_at: list[float] = []
        self.silent_after: int | None = None
        self.skip_at: int | None = None

    @property
    def info(self) -> BoardInfo:
        return self.inner.info

    def read_inputs(self) -> Inputs:
        return self.inner.read_inputs()

    def write_outputs(self, ao0_v: float, ao1_v: float) -> None:
        self.inner.write_outputs(ao0_v, ao1_v)

    def zero(self) -> None:
        self.inner.zero()

    def pacing_refusal(self, period_s: float, samples: int) -> str | None:
        return self.inner.pacing_refusal(period_s, samples)

    def start_paced(self, table_v: NDArray[np.float64], period_s: float) -> PacedPlayback:
        self.started_at = self.clock.now()
        return Spied(self.inner.start_paced(table_v, period_s), self.clock, self)


def paced_move(
    rig: RigConfig,
    tmp_path: Path,
    board: SpyBoard,
    abort: AbortRequest | None = None,
    progress: list[Progress] | None = None,
) -> RunResult:
    seen = progress if progress is not None else []
    return run_move(
        rig,
        board,
        board.clock,
        THESIS,
        MoveOptions(runs_dir=tmp_path, board_url="sim://?pacing=board", pacing="board"),
        abort=abort,
        progress=seen.append,
    )


def test_a_trip_stops_the_scan_within_one_poll(rig: RigConfig, tmp_path: Path) -> None:
    clock = VirtualClock()
    board = SpyBoard(rig, clock, "&fault=stuck-pot&at=1")
    result = paced_move(rig, tmp_path, board)
    meta = read_meta(result.run_dir)
    assert result.status == "aborted" and "potentiometer readings unchanged" in result.reason
    s = samples(result.run_dir)
    tripped = int(s["k"][-1])  # the tripping row is the last one recorded
    assert board.started_at is not None
    due = board.started_at + tripped * rig.control.period
    assert board.stopped_at and board.stopped_at[0] - due <= POLL_S + 1e-9
    assert meta["outputs_zeroed"] is True
    assert board.inner.read_inputs()[0] == 0.0  # the D/A's loop-back reads 0 V


def test_an_abort_stops_the_scan_within_one_poll(rig: RigConfig, tmp_path: Path) -> None:
    clock = VirtualClock()
    board = SpyBoard(rig, clock)
    abort = AbortRequest()
    asked: list[float] = []

    def progress(p: Progress) -> None:
        if p.stage == "move" and p.tick >= 100 and not asked:
            asked.append(clock.now())
            abort.request("SIGINT received", 130)

    result = run_move(
        rig,
        board,
        clock,
        THESIS,
        MoveOptions(runs_dir=tmp_path, board_url="sim://?pacing=board"),
        abort=abort,
        progress=progress,
    )
    assert (result.status, result.exit_code) == ("aborted", 130)
    assert result.reason == "SIGINT received"
    assert asked and board.stopped_at[0] - asked[0] <= POLL_S + 1e-9
    assert read_meta(result.run_dir)["outputs_zeroed"] is True
    assert len(samples(result.run_dir)["k"]) < 120


def test_a_board_that_stops_sending_rows_is_a_fault_after_max_gap(
    rig: RigConfig, tmp_path: Path
) -> None:
    clock = VirtualClock()
    board = SpyBoard(rig, clock)
    board.silent_after = 50
    result = paced_move(rig, tmp_path, board)
    assert result.status == "failed"
    assert result.reason.startswith("board error: no A/D rows from the board for ")
    assert "control.max_gap 50 ms" in result.reason
    s = samples(result.run_dir)
    assert len(s["k"]) == 50
    # the fault came one max_gap after the last rows, not before, and not much after
    assert board.started_at is not None
    silent_from = board.started_at + 50 * rig.control.period
    assert 0.05 < board.stopped_at[0] - silent_from <= 0.05 + 2 * POLL_S
    assert read_meta(result.run_dir)["outputs_zeroed"] is True


@pytest.mark.parametrize("skip_at", [0, 73])
def test_a_row_the_board_skipped_is_a_fault(rig: RigConfig, tmp_path: Path, skip_at: int) -> None:
    clock = VirtualClock()
    board = SpyBoard(rig, clock)
    board.skip_at = skip_at
    result = paced_move(rig, tmp_path, board)
    assert result.status == "failed"
    assert f"the board skipped samples {skip_at} to" in result.reason
    assert len(samples(result.run_dir)["k"]) == skip_at
