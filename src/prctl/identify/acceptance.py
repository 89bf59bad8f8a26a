"""How well a rig written by `prctl identify` serves the plant it was identified on.

The rig's config is left as shipped (the motors' nameplate as the rig's file has it) while
the simulated board plays another motor (a plant overlay): the experiment must find the
motor's observable combinations, and the written rig must plan tables and carry PID gains
that work on that motor. Per plant: the command's wall time (a fresh process, virtual
time); the written values against the plant's *true effective* values (those that make the
rig's model, with its R, Kt, Kb and D, show what the plant shows: `estimate`); PID moves
with the written rig at `tune.landing.TARGETS` (A/D counts off the plan); feedforward moves
there and at three longer moves with the written rig and with a rig of the plant's true
values (error per unit).
`scripts/identify_unknown_motor.py` prints these figures and the slow test asserts them:
one computation.
"""

from __future__ import annotations

import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from prctl.config import RigConfig, load_rig, with_plant
from prctl.identify.estimate import model_observed, motor_values
from prctl.identify.excitation import AXES
from prctl.identify.fit import with_motor
from prctl.plant.dynamics import Drives
from prctl.tune.landing import TARGETS, Landing, land

#: the board's pot noise (V) and seeds: the experiment's, the moves'
NOISE = 0.001
IDENTIFY_SEED = 11
MOVE_SEED = 1
#: where the feedforward moves go: the PID's set points and three longer moves (whose
#: tables from the printed tables' values land on the prototype, docs/design.md §5)
FEEDFORWARD_TARGETS = (*TARGETS["prototype"], (0.3, 0.3), (-0.2, 0.25), (0.3, -0.2))
#: the keys identify fits, compared against the true effective values
KEYS = ("J", "Tc", "Ts", "gear_ratio", "stribeck_velocity")


@dataclass(frozen=True)
class Identified:
    plant: str
    returncode: int
    seconds: float
    written: Path
    stderr: str


def run_identify(rig: str, plant: str, directory: Path) -> Identified:
    """`prctl identify --rig RIG` on `sim://?plant=PLANT`, as a fresh process."""
    board = f"sim://?plant={plant}&noise={NOISE}&seed={IDENTIFY_SEED}"
    written = directory / "identified.toml"
    command = [
        *(sys.executable, "-m", "prctl", "identify", "--rig", rig, "--board", board),
        *("--virtual-time", "--yes", "--write", str(written)),
        *("--runs-dir", str(directory / "runs")),
    ]
    start = time.perf_counter()
    done = subprocess.run(command, capture_output=True, text=True, check=False)
    seconds = time.perf_counter() - start
    return Identified(plant, done.returncode, seconds, written, done.stderr)


def effective_truth(rig: RigConfig, plant: str) -> dict[str, dict[str, float]]:
    """Per axis, the rig's motor values that make its model show what `plant` shows."""
    truth = with_plant(rig, plant)
    out: dict[str, dict[str, float]] = {
        axis: motor_values(rig, axis, model_observed(truth, axis)) for axis in AXES
    }
    # and the Stribeck velocity at the plant's joint speed
    effective = rig
    for axis in AXES:
        effective = with_motor(effective, axis, out[axis])
    plant_drives, drives = Drives.of(truth), Drives.of(effective)
    for axis in AXES:
        plant_drive, drive = getattr(plant_drives, axis), getattr(drives, axis)
        ratio = drive.gearing / plant_drive.gearing
        out[axis]["stribeck_velocity"] = plant_drive.motor.stribeck_velocity * ratio
    return out


def value_errors(rig: RigConfig, plant: str, found: RigConfig) -> dict[str, dict[str, float]]:
    """Per axis and key: found over true effective, minus 1."""
    truth = effective_truth(rig, plant)
    return {
        axis: {
            key: float(getattr(getattr(found, axis).motor, key)) / truth[axis][key] - 1.0
            for key in KEYS
        }
        for axis in AXES
    }


def move_url(plant: str) -> str:
    return f"sim://?plant={plant}&noise={NOISE}&seed={MOVE_SEED}"


def pid_moves(found: RigConfig, plant: str) -> dict[tuple[float, float], Landing]:
    """PID moves with the written rig at its set points."""
    return {target: land(found, move_url(plant), target) for target in TARGETS["prototype"]}


@dataclass(frozen=True)
class Feedforward:
    """A feedforward move with a table from the plant's true values, and one with the
    written rig's: where each landed (the picture point's error per unit, per coordinate)."""

    true: Landing
    found: Landing

    @property
    def true_pu(self) -> float:
        return self.true.worst_pu

    @property
    def found_pu(self) -> float:
        return self.found.worst_pu

    @property
    def difference(self) -> float:
        """How far apart the two landed, per unit of the target's coordinates."""
        pairs = ((self.true.error_x, self.found.error_x), (self.true.error_y, self.found.error_y))
        return max((abs(a - b) for a, b in pairs if a is not None and b is not None), default=0.0)


def feedforward_moves(
    rig: RigConfig, found: RigConfig, plant: str
) -> dict[tuple[float, float], Feedforward]:
    """Feedforward moves at the set points with the plant's true values and the written rig."""
    truth = with_plant(rig, plant)
    url = move_url(plant)
    return {
        target: Feedforward(
            land(truth, url, target, "feedforward"), land(found, url, target, "feedforward")
        )
        for target in FEEDFORWARD_TARGETS
    }


def written_rig(identified: Identified) -> RigConfig:
    return load_rig(str(identified.written))
