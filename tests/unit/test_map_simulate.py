"""A map's batched moves end exactly as `prctl run` ends each of them on `sim://`.

`prctl.map.simulate.play_moves` plays many tables at once (the batched plant, the batched
PID, the safety checks over arrays); here each of its moves is compared with `run_move`
of the same set point on the same simulated board in virtual time: the same final pose
(the mean of the last readings), the same status, the same number of ticks (an aborted
move, a pid move that landed early).
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import pytest

from prctl.boards.registry import open_board
from prctl.clock import VirtualClock
from prctl.config import load_rig, with_plant
from prctl.map.simulate import play_moves
from prctl.plan.moveplan import plan_table
from prctl.records.schema import Mode
from prctl.runner import MoveOptions, Target, run_move
from prctl.runner.abort import AbortRequest
from prctl.runner.start import measure_start

INCH = 0.0254
URL = "sim://?plant=prototype-tables"
#: the thesis's set point; one that runs xoa out of its travel in feedforward (aborted);
#: one so small that theta barely moves
POINTS = {
    "feedforward": [(0.1378, 0.1378), (0.3, 0.05), (0.01, 0.01)],
    "pid": [(0.1378, 0.1378), (0.01, 0.01)],
}


@pytest.mark.parametrize("mode", ["feedforward", "pid"])
def test_each_batched_move_ends_as_its_run(mode: Mode) -> None:
    rig = load_rig("prototype")
    plant = with_plant(rig, "prototype-tables")
    points = POINTS[mode]
    with open_board(URL, rig, VirtualClock()) as board:
        start = measure_start(rig, board, AbortRequest()).pose
    tables = [plan_table(rig, start, x * INCH, y * INCH) for x, y in points]
    played = play_moves(rig, [plant] * len(points), start, tables, mode)
    statuses = []
    for m, (x, y) in enumerate(points):
        clock = VirtualClock()
        with tempfile.TemporaryDirectory() as runs, open_board(URL, rig, clock) as board:
            result = run_move(
                rig,
                board,
                clock,
                Target(x * INCH, y * INCH),
                MoveOptions(mode, runs_dir=Path(runs)),
            )
        meta = result.meta
        final = meta["final"]
        assert final is not None
        assert played.theta[m] == pytest.approx(final["theta_rad"], abs=1e-12)
        assert played.xoa[m] == pytest.approx(final["xoa_m"], abs=1e-12)
        assert bool(played.aborted[m]) == (str(result.status) == "aborted")
        assert int(played.end_tick[m]) + 1 == meta["timing"]["ticks"]
        statuses.append((str(result.status), meta["timing"]["ticks"]))
    # the cases the points were chosen for are there: an abort in feedforward, a pid
    # move that landed before the settle ran out beside one that did not land as soon
    if mode == "feedforward":
        assert [s for s, _ in statuses] == ["completed", "aborted", "completed"]
    else:
        assert len({ticks for _, ticks in statuses}) == 2
