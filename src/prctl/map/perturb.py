"""`--perturb "theta.motor.Tc=±5%,…" --samples K`: K plants drawn from motor tolerances.

Each named motor value of the plant is scaled by a factor drawn uniformly within its
tolerance, independently per value and per plant, from a seeded generator: the same
request draws the same plants, wherever it runs. A draw that would leave a motor's
Coulomb friction above its static friction is capped there (Ts ≥ Tc is what a motor is).
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from prctl.config import Motor, RigConfig
from prctl.errors import ConfigError
from prctl.text import shown

FORM = 'AXIS.motor.NAME=±P% joined by commas, e.g. "theta.motor.Tc=±5%,xoa.motor.Ts=±3%"'
_ITEM = re.compile(r"^(theta|xoa)\.motor\.(\w+)=(?:±|\+-|\+/-)([0-9]+(?:\.[0-9]*)?)%$")
#: the motor values a tolerance may be given for
NAMES = ("J", "R", "L", "Kt", "Kb", "D", "Tc", "Ts", "stribeck_velocity", "supply")
#: more than this would flip signs or zero a value
MAX_PERCENT = 50.0
MAX_SAMPLES = 10_000


@dataclass(frozen=True)
class Tolerance:
    axis: str
    name: str
    fraction: float  # ± this times the value

    @property
    def key(self) -> str:
        return f"{self.axis}.motor.{self.name}"


def parse_perturb(text: str, plant: RigConfig) -> list[Tolerance]:
    """The tolerances of `--perturb`; anything wrong is one `ConfigError` line."""
    tolerances: list[Tolerance] = []
    for item in text.replace(" ", "").split(","):
        match = _ITEM.match(item)
        if match is None:
            raise ConfigError(f"cannot read {shown(item)}; write {FORM}", key="--perturb")
        axis, name, percent = match.group(1), match.group(2), float(match.group(3))
        if name not in NAMES:
            raise ConfigError(
                f"{axis}.motor.{name} has no tolerance to draw from; name one of "
                f"{', '.join(NAMES)}",
                key="--perturb",
            )
        if not 0 < percent <= MAX_PERCENT:
            raise ConfigError(
                f"{axis}.motor.{name}: the tolerance must be above 0 and at most "
                f"{MAX_PERCENT:g} %, got {percent:g} %",
                key="--perturb",
            )
        if getattr(_motor(plant, axis), name) is None:
            raise ConfigError(
                f"{axis}.motor.{name} is not given for the plant, so it cannot be perturbed",
                key="--perturb",
            )
        if any(t.axis == axis and t.name == name for t in tolerances):
            raise ConfigError(f"{axis}.motor.{name} is given twice", key="--perturb")
        tolerances.append(Tolerance(axis, name, percent / 100.0))
    return tolerances


def samples_count(value: int) -> int:
    if not 1 <= value <= MAX_SAMPLES:
        raise ConfigError(
            f"--samples must be from 1 to {MAX_SAMPLES}, got {value}", key="--samples"
        )
    return value


def draw_plants(
    plant: RigConfig, tolerances: list[Tolerance], samples: int, seed: int
) -> list[RigConfig]:
    """`samples` plants, each `plant` with every toleranced value scaled by its draw."""
    rng = np.random.default_rng(seed)
    factors = rng.uniform(-1.0, 1.0, size=(samples, len(tolerances)))
    plants = []
    for row in factors:
        motors = {"theta": plant.theta.motor, "xoa": plant.xoa.motor}
        for tol, u in zip(tolerances, row, strict=True):
            motor = motors[tol.axis]
            value = getattr(motor, tol.name)
            motors[tol.axis] = motor.model_copy(update={tol.name: value * (1.0 + tol.fraction * u)})
        for axis, motor in motors.items():
            if motor.Tc > motor.Ts:
                motors[axis] = motor.model_copy(update={"Tc": motor.Ts})
        plants.append(
            plant.model_copy(
                update={
                    "theta": plant.theta.model_copy(update={"motor": motors["theta"]}),
                    "xoa": plant.xoa.model_copy(update={"motor": motors["xoa"]}),
                }
            )
        )
    return plants


def _motor(rig: RigConfig, axis: str) -> Motor:
    motor: Motor = rig.theta.motor if axis == "theta" else rig.xoa.motor
    return motor
