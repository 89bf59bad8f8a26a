"""Re-simulating a recorded run: the D/A volts it wrote, played into the plant model.

The volts come from samples.csv (what the loop actually wrote each tick), not from
table.csv (what it planned to write): the written volts include any PID correction,
the backend's clamping, the zeros of the settle phase and an abort's early stop, so the
simulation differs from the record only by the plant and not by the controller. A tick
whose write did not return (NaN volts) ends the replay there: after it the outputs were
zeroed, and the record no longer says when.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from prctl.comparison import Comparison, FloatArray, compare_joint
from prctl.config import RigConfig
from prctl.errors import ConfigError
from prctl.plan.planner import Pose
from prctl.records.reader import RunRecord
from prctl.records.schema import missing_as_none
from prctl.runner.outcome import picture_error


@dataclass(frozen=True)
class Replay:
    """The simulated joints, tick by tick, and how they compare with the record."""

    t: FloatArray
    theta: FloatArray
    xoa: FloatArray
    #: ticks whose D/A volts were replayed
    ticks_played: int
    comparison: Comparison

    @property
    def joints(self) -> dict[str, FloatArray]:
        """The simulated joints by the record's column names."""
        return {"theta_rad": self.theta, "xoa_m": self.xoa}


def recorded_start(record: RunRecord) -> Pose:
    start = record.meta["start"]
    return Pose(theta=float(start["theta_rad"]), xoa=float(start["xoa_m"]))


def written_ticks(ao0: FloatArray, ao1: FloatArray) -> int:
    """How many ticks from the first wrote both D/A outputs."""
    unwritten = np.flatnonzero(~(np.isfinite(ao0) & np.isfinite(ao1)))
    return int(unwritten[0]) if unwritten.size else int(ao0.size)


def measured_final(record: RunRecord, column: Literal["theta_rad", "xoa_m"]) -> float:
    """The run's reported final joint (settled and averaged), else its last reading."""
    final = missing_as_none(lambda: record.meta["final"])
    if final is not None:
        return float(final[column])
    readings = record.samples[column]
    return float(readings[np.isfinite(readings)][-1])


def replay(record: RunRecord, plant: RigConfig) -> Replay:
    """Play the record's written D/A volts from its start pose into `plant`."""
    from prctl.plant import simulate_dac

    samples = record.samples
    played = written_ticks(samples["ao0_v"], samples["ao1_v"])
    if played == 0:
        raise ConfigError("the run wrote no D/A volts to replay", source=str(record.path))
    sim = simulate_dac(
        plant, recorded_start(record), samples["ao0_v"][:played], samples["ao1_v"][:played]
    )
    x, y = float(record.meta["target"]["x_m"]), float(record.meta["target"]["y_m"])
    axes: tuple[tuple[str, Literal["theta_rad", "xoa_m"]], ...] = (
        ("theta", "theta_rad"),
        ("xoa", "xoa_m"),
    )
    joints = {
        name: compare_joint(
            samples["t_s"],
            samples[column],
            sim.t,
            getattr(sim, name),
            planned=record.table[column],
            measured_final=measured_final(record, column),
        )
        for name, column in axes
    }
    error = picture_error(plant, x, y, sim.final)
    measured = missing_as_none(lambda: record.meta["error_pu"]) or {"x": None, "y": None}
    comparison = Comparison(
        theta=joints["theta"],
        xoa=joints["xoa"],
        measured_error_pu={"x": measured["x"], "y": measured["y"]},
        simulated_error_pu={"x": error.x, "y": error.y},
    )
    return Replay(t=sim.t, theta=sim.theta, xoa=sim.xoa, ticks_played=played, comparison=comparison)
