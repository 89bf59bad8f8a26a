"""`--mode pid` over many moves at once: `runner.pid.Pid` and `runner.control.Landing`
with an array over the moves in place of each float.

Every operation is the scalar one's, in its order, so that a batched move's commands are
the ones `prctl run` computes for it (tests/unit/test_map_sweep.py compares them with
`run_move` itself); the branches become masks.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from prctl.runner.outcome import FINAL_SAMPLES
from prctl.runner.pid import Pid

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]


class BatchPid:
    """`Pid` (one joint's gains, shared by every move) over `size` moves."""

    def __init__(self, pid: Pid, size: int) -> None:
        self.pid = pid
        self.integral = np.full(size, pid.integral)
        self.previous: FloatArray | None = None
        self.rate = np.full(size, pid.rate)

    def step(
        self,
        setpoint: FloatArray,
        velocity: FloatArray,
        measured: FloatArray,
        feedforward: FloatArray,
        holding: bool,
    ) -> FloatArray:
        """`Pid.step` for every move: the motor volts for this tick (unclipped)."""
        p = self.pid
        error = setpoint - measured
        if self.previous is not None:
            raw = (measured - self.previous) / p.dt
            self.rate = p.smoothing * self.rate + (1.0 - p.smoothing) * raw
        self.previous = measured
        fixed = feedforward + p.kp * error + p.kd * (velocity - self.rate)
        candidate = self.integral + error * p.dt
        if holding:
            push = fixed - feedforward + p.ki * candidate
            kick = np.where(push != 0.0, np.copysign(p.friction, push), 0.0)
            fixed = np.where(np.abs(error) > p.tolerance, fixed + kick, fixed)
        u = fixed + p.ki * candidate
        inside = (p.u_low < u) & (u < p.u_high)
        unwinding = ((u >= p.u_high) & (error < 0)) | ((u <= p.u_low) & (error > 0))
        accept = inside | unwinding
        held = fixed + p.ki * self.integral
        self.integral = np.where(accept, candidate, self.integral)
        out: FloatArray = np.where(accept, u, held)
        return out


class BatchLanding:
    """`Landing` over the moves: the last `FINAL_SAMPLES` errors of each, summed in the
    order the scalar one sums them."""

    def __init__(self, tolerance: float, size: int) -> None:
        self.tolerance = tolerance
        self.errors = np.zeros((size, FINAL_SAMPLES))
        self.count = 0

    def add(self, error: FloatArray) -> BoolArray:
        self.errors[:, :-1] = self.errors[:, 1:]
        self.errors[:, -1] = error
        self.count += 1
        if self.count < FINAL_SAMPLES:
            return np.zeros(error.shape, dtype=np.bool_)
        half = FINAL_SAMPLES // 2
        columns = [self.errors[:, j] for j in range(FINAL_SAMPLES)]
        first = _sum(columns[:half]) / half
        second = _sum(columns[half:]) / (FINAL_SAMPLES - half)
        mean = _sum(columns) / FINAL_SAMPLES
        landed: BoolArray = (np.abs(mean) <= self.tolerance) & (
            np.abs(second - first) <= self.tolerance / 2
        )
        return landed


def _sum(columns: list[FloatArray]) -> FloatArray:
    """Python's `sum` of a list: from 0, left to right."""
    total: FloatArray = np.zeros_like(columns[0])
    for column in columns:
        total = total + column
    return total
