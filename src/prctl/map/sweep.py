"""A map's sweep: every set point planned, its moves cut into chunks, played, measured.

The moves of a map are its reachable set points times its plants (the sim:// plant, then
any perturbed ones); they are cut into chunks of `CHUNK_MOVES`, each played by
`simulate.play_moves` wherever the chunks are sent (here, or a Dask cluster: `cluster`),
and put back in order, so the result is the same wherever and however many at a time
they ran. What each move
achieved is then measured as a run's record measures it (`runner.outcome`).
"""

from __future__ import annotations

import multiprocessing
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from prctl.config import RigConfig
from prctl.errors import ConfigError, UnreachableError
from prctl.map.simulate import Played, play_moves
from prctl.map.workspace import SetPoint
from prctl.plan.inverse_model import CommandTable
from prctl.plan.moveplan import plan_table
from prctl.plan.planner import Pose
from prctl.records.schema import Mode
from prctl.runner.control import tolerance
from prctl.runner.sensors import ai_lsb

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

#: moves played at once: big enough that numpy's per-call cost is spread thin, small
#: enough that progress shows and a cluster's workers share the work
CHUNK_MOVES = 500
#: an axis that covered less than this part of its planned travel stuck on the way
STUCK_REACHED = 0.5


@dataclass(frozen=True)
class Chunk:
    """One piece of a sweep's work, complete in itself (it is sent to other processes)."""

    rig: RigConfig
    plants: list[RigConfig]
    start: Pose
    tables: list[CommandTable]
    mode: Mode


def play_chunk(chunk: Chunk) -> Played:
    return play_moves(chunk.rig, chunk.plants, chunk.start, chunk.tables, chunk.mode)


#: plays the chunks, yielding (index, result) as each is done, in any order
Executor = Callable[[list[Chunk]], Iterator[tuple[int, Played]]]


def local_executor(chunks: list[Chunk]) -> Iterator[tuple[int, Played]]:
    for index, chunk in enumerate(chunks):
        yield index, play_chunk(chunk)


def process_executor(jobs: int) -> Executor:
    """Chunks played by `jobs` processes of this machine (forked: no start-up to repeat)."""

    def run(chunks: list[Chunk]) -> Iterator[tuple[int, Played]]:
        if jobs <= 1 or len(chunks) <= 1:
            yield from local_executor(chunks)
            return
        context = multiprocessing.get_context("fork")
        with ProcessPoolExecutor(min(jobs, len(chunks)), mp_context=context) as pool:
            futures = {pool.submit(play_chunk, chunk): i for i, chunk in enumerate(chunks)}
            for future in as_completed(futures):
                yield futures[future], future.result()

    return run


def chunk_sizes(moves: int, modes: int, parallel: int) -> list[int]:
    """One mode's moves cut into chunks of at most `CHUNK_MOVES`, and into enough of them
    that `parallel` processes all have work (the cut changes no result: each move is
    played as it would be alone)."""
    wanted = max(-(-moves // CHUNK_MOVES), -(-parallel // modes), 1)
    count = min(wanted, max(moves, 1))
    size, extra = divmod(moves, count)
    return [size + 1] * extra + [size] * (count - extra)


@dataclass(frozen=True)
class Sweep:
    rig: RigConfig  # the controller's: the table and the PID come from it
    plants: list[RigConfig]  # [the sim:// plant, then the perturbed ones]
    start: Pose
    points: list[SetPoint]
    modes: tuple[Mode, ...]


@dataclass(frozen=True)
class Planned:
    """Each set point's table, or why the planner refused it."""

    tables: list[CommandTable | None]
    reasons: list[str]

    @property
    def reachable(self) -> list[int]:
        return [i for i, t in enumerate(self.tables) if t is not None]


def plan_points(sweep: Sweep) -> Planned:
    tables: list[CommandTable | None] = []
    reasons: list[str] = []
    for p in sweep.points:
        try:
            tables.append(plan_table(sweep.rig, sweep.start, p.x_m, p.y_m))
            reasons.append("")
        except UnreachableError as exc:
            tables.append(None)
            reasons.append(str(exc))
    if not any(t is not None for t in tables):
        raise ConfigError(
            "no set point of the map is reachable from the start pose", key="--points"
        )
    return Planned(tables, reasons)


@dataclass(frozen=True)
class Outcomes:
    """One mode's moves, measured: arrays (reachable points, plants)."""

    aborted: BoolArray
    theta: FloatArray
    xoa: FloatArray
    #: the picture point reached, m
    x_reached: FloatArray
    y_reached: FloatArray
    #: final minus planned joint, in A/D counts of its pot
    theta_counts: FloatArray
    xoa_counts: FloatArray
    landed: BoolArray
    stuck: BoolArray


def sweep_moves(
    sweep: Sweep,
    planned: Planned,
    executor: Executor = local_executor,
    progress: Callable[[int], None] | None = None,
    parallel: int = 1,
) -> dict[Mode, Outcomes]:
    """Every reachable set point's move on every plant, in each mode; `progress` is
    told how many moves are done as chunks finish; `parallel`: how many chunks the
    executor can play at once."""
    tables = [t for t in planned.tables if t is not None]
    moves = [(p, s) for p in range(len(tables)) for s in range(len(sweep.plants))]
    chunks: list[Chunk] = []
    spans: list[tuple[Mode, int, int]] = []
    for mode in sweep.modes:
        first = 0
        for size in chunk_sizes(len(moves), len(sweep.modes), parallel):
            part = moves[first : first + size]
            chunks.append(
                Chunk(
                    sweep.rig,
                    [sweep.plants[s] for _, s in part],
                    sweep.start,
                    [tables[p] for p, _ in part],
                    mode,
                )
            )
            spans.append((mode, first, first + len(part)))
            first += size
    results: dict[int, Played] = {}
    done = 0
    for index, played in executor(chunks):
        results[index] = played
        done += len(chunks[index].tables)
        if progress is not None:
            progress(done)
    shape = (len(tables), len(sweep.plants))
    out: dict[Mode, Outcomes] = {}
    for mode in sweep.modes:
        parts = [results[i] for i, span in enumerate(spans) if span[0] == mode]
        out[mode] = _measure(sweep, tables, parts, shape)
    return out


def _joined(parts: Iterable[Played], field: str, shape: tuple[int, int]) -> NDArray[np.generic]:
    return np.concatenate([getattr(p, field) for p in parts]).reshape(shape)


def _measure(
    sweep: Sweep,
    tables: list[CommandTable],
    parts: list[Played],
    shape: tuple[int, int],
) -> Outcomes:
    rig = sweep.rig
    g = rig.geometry
    theta = _joined(parts, "theta", shape).astype(np.float64)
    xoa = _joined(parts, "xoa", shape).astype(np.float64)
    aborted = _joined(parts, "aborted", shape).astype(np.bool_)
    # runner.outcome.picture_point, over the arrays
    x_reached = g.x_camera - (xoa + g.l1 * np.cos(theta))
    y_reached = -(g.l1 * np.sin(theta))
    lsb = ai_lsb(rig)
    per_theta = abs(rig.theta.sensor_gain) * lsb
    per_xoa = abs(rig.xoa.sensor_gain) * lsb
    end_theta = np.array([[t.trajectory.theta[-1]] for t in tables])
    end_xoa = np.array([[t.trajectory.xoa[-1]] for t in tables])
    theta_counts = (theta - end_theta) / per_theta
    xoa_counts = (xoa - end_xoa) / per_xoa
    landed = (
        ~aborted
        & (np.abs(theta_counts) <= tolerance(rig, rig.theta) / per_theta)
        & (np.abs(xoa_counts) <= tolerance(rig, rig.xoa) / per_xoa)
    )
    start = sweep.start
    stuck = _short(start.theta, end_theta, theta, 4 * per_theta) | _short(
        start.xoa, end_xoa, xoa, 4 * per_xoa
    )
    return Outcomes(
        aborted, theta, xoa, x_reached, y_reached, theta_counts, xoa_counts, landed, stuck
    )


def _short(start: float, end: FloatArray, final: FloatArray, resolution: float) -> BoolArray:
    """Covered less than `STUCK_REACHED` of a planned travel of at least `resolution`
    (`runner.outcome.reached`)."""
    planned = end - start
    with np.errstate(divide="ignore", invalid="ignore"):
        covered = (final - start) / planned
    short: BoolArray = (np.abs(planned) >= resolution) & (covered < STUCK_REACHED)
    return short
