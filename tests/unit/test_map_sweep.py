"""A sweep's result does not depend on how its moves are cut or where the pieces run."""

from __future__ import annotations

import numpy as np
import pytest

from prctl.config import load_rig, with_plant
from prctl.map.sweep import (
    CHUNK_MOVES,
    Sweep,
    chunk_sizes,
    plan_points,
    process_executor,
    sweep_moves,
)
from prctl.map.workspace import SetPoint
from prctl.plan.moveplan import home_pose

INCH = 0.0254


@pytest.mark.parametrize(
    ("moves", "modes", "parallel"),
    [(0, 1, 1), (1, 2, 8), (10, 1, 2), (10, 2, 2), (1001, 1, 1), (1001, 2, 2), (7, 1, 3)],
)
def test_chunks_cover_the_moves_and_give_every_process_work(
    moves: int, modes: int, parallel: int
) -> None:
    sizes = chunk_sizes(moves, modes, parallel)
    assert sum(sizes) == moves
    assert all(0 < s <= CHUNK_MOVES for s in sizes) or moves == 0
    assert len(sizes) * modes >= min(parallel, moves * modes)
    assert max(sizes) - min(sizes) <= 1


def test_the_same_map_in_one_piece_here_or_in_pieces_on_two_processes() -> None:
    rig = load_rig("prototype")
    plant = with_plant(rig, "prototype-tables")
    points = [SetPoint(x * INCH, y * INCH) for x in (-0.1, 0.05, 0.2) for y in (-0.2, 0.1, 0.3)]
    sweep = Sweep(rig, [plant, rig], home_pose(rig), points, ("feedforward",))
    planned = plan_points(sweep)
    whole = sweep_moves(sweep, planned)["feedforward"]
    done: list[int] = []
    pieces = sweep_moves(sweep, planned, process_executor(2), done.append, parallel=5)[
        "feedforward"
    ]
    assert len(done) == 5 and done[-1] == len(planned.reachable) * 2
    for name in ("theta", "xoa", "aborted", "landed", "stuck", "theta_counts"):
        assert np.array_equal(getattr(whole, name), getattr(pieces, name)), name
    # the two plants differ, so the comparison is of something
    assert not np.array_equal(whole.theta[:, 0], whole.theta[:, 1])
