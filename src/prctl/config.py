"""Rig configs: TOML files whose physical values carry units, validated into SI.

Every value is checked against its bound (`config_bounds`) as it is converted, so a config
that loads is one `run` can use; where the file is and how it is read is `config_files`.
Plant overlays (`configs/plants/`) replace motor and geometry values for the simulated plant
only.
"""

from __future__ import annotations

import copy
import warnings
from collections.abc import Mapping
from typing import Annotated, Any, Literal

from pydantic import (
    AfterValidator,
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    ValidationError,
    model_validator,
)

from prctl.config_bounds import BOUNDS, MAX_BOARD_URL, MAX_DESCRIPTION, NAME_PATTERN, NAME_RULE
from prctl.config_files import read_toml, resolve_plant, resolve_rig
from prctl.errors import ConfigError
from prctl.text import shown
from prctl.units import to_si

KT_KB_TOLERANCE = 0.05


class ConfigWarning(UserWarning):
    """A config is valid but suspicious (e.g. Kt and Kb disagree in SI)."""


def _quantity(unit: str, bound: str) -> Any:
    """A value written with a unit convertible to `unit`, in SI within `BOUNDS[bound]`."""
    shown_unit = "" if unit == "dimensionless" else unit

    def convert(value: object) -> float:
        si = to_si(value, unit)
        BOUNDS[bound].check(si, shown_unit)
        return si

    return BeforeValidator(convert)


def _count(bound: str) -> Any:
    """A whole number within `BOUNDS[bound]` (pydantic has refused fractions and inf)."""

    def check(value: int) -> int:
        BOUNDS[bound].check(value, "")
        return value

    return AfterValidator(check)


def _pair(unit: str, bound: str) -> Any:
    """`[low, high]`, both ends with a unit convertible to `unit`, within `BOUNDS[bound]`."""

    def convert(value: object) -> tuple[float, float]:
        if not isinstance(value, list | tuple) or len(value) != 2:
            raise ValueError(f'expected [low, high], e.g. ["-1 {unit}", "1 {unit}"]')
        low, high = (to_si(v, unit) for v in value)
        if not low < high:
            raise ValueError(f"expected low < high, got {shown(value[0])}, {shown(value[1])}")
        for end in (low, high):
            BOUNDS[bound].check(end, unit)
        return (low, high)

    return BeforeValidator(convert)


def _name(value: str) -> str:
    if not NAME_PATTERN.fullmatch(value):
        raise ValueError(f"{shown(value)} is not a safe name: use {NAME_RULE}")
    return value


def _one_line(limit: int) -> Any:
    def check(value: str) -> str:
        if len(value) > limit or not value.isprintable():
            raise ValueError(f"expected one printable line of at most {limit} characters")
        return value

    return AfterValidator(check)


Length = Annotated[float, _quantity("m", "length")]
Position = Annotated[float, _quantity("m", "position")]
Radius = Annotated[float, _quantity("m", "radius")]
Mass = Annotated[float, _quantity("kg", "mass")]
Inertia = Annotated[float, _quantity("kg*m**2", "inertia")]
Resistance = Annotated[float, _quantity("ohm", "resistance")]
Inductance = Annotated[float, _quantity("H", "inductance")]
TorqueConstant = Annotated[float, _quantity("N*m/A", "torque_constant")]
BackEmf = Annotated[float, _quantity("V*s/rad", "back_emf")]
Damping = Annotated[float, _quantity("N*m*s/rad", "damping")]
Friction = Annotated[float, _quantity("N*m", "friction")]
AngularSpeed = Annotated[float, _quantity("rad/s", "stribeck_velocity")]
Supply = Annotated[float, _quantity("V", "supply")]
PeakCurrent = Annotated[float, _quantity("A", "peak_current")]
Angle = Annotated[float, _quantity("rad", "angle")]
Ratio = Annotated[float, _quantity("dimensionless", "gear_ratio")]
AmpGain = Annotated[float, _quantity("dimensionless", "amp_gain")]
AngleRange = Annotated[tuple[float, float], _pair("rad", "angle")]
PositionRange = Annotated[tuple[float, float], _pair("m", "position")]
VoltRange = Annotated[tuple[float, float], _pair("V", "volts")]
Channel = Annotated[int, _count("channel")]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class Motor(_Strict):
    """A geared PM DC motor as seen at its shaft (seed Appendix B, C)."""

    J: Inertia
    R: Resistance
    L: Inductance | None = None
    Kt: TorqueConstant
    Kb: BackEmf
    D: Damping
    Tc: Friction
    Ts: Friction
    gear_ratio: Ratio
    radius: Radius | None = None
    stribeck_velocity: AngularSpeed = 1.0
    supply: Supply = 24.0
    peak_current: PeakCurrent | None = None

    @model_validator(mode="after")
    def _static_at_least_coulomb(self) -> Motor:
        if self.Ts < self.Tc:
            raise ValueError("Ts (static friction) must be at least Tc (Coulomb friction)")
        return self


#: the derivative filter's cut-off when a config gives none (a pot's noise is white;
#: the loop's crossover is near 5 Hz, so 20 Hz costs it little phase)
DERIVATIVE_CUTOFF = 20.0


class Pid(_Strict):
    """Feedback on the joint, in motor volts (before the amplifier's 1/2).

    `kd` acts on the measurement filtered at `derivative_cutoff` (Hz); `tolerance` is
    how close the settle counts the joint as landed (None: one A/D count of its pot);
    `friction_compensation` adds the motor's Coulomb friction in the direction the
    correction pushes while holding.
    """

    kp: float
    ki: float
    kd: float
    derivative_cutoff: Annotated[float, _quantity("Hz", "cutoff")] = DERIVATIVE_CUTOFF
    tolerance: float | None = None
    friction_compensation: bool = True


class ThetaPid(Pid):
    kp: Annotated[float, _quantity("V/rad", "pid_gain")]
    ki: Annotated[float, _quantity("V/(rad*s)", "pid_gain")]
    kd: Annotated[float, _quantity("V*s/rad", "pid_gain")]
    tolerance: Annotated[float, _quantity("rad", "angle_tolerance")] | None = None


class XoaPid(Pid):
    kp: Annotated[float, _quantity("V/m", "pid_gain")]
    ki: Annotated[float, _quantity("V/(m*s)", "pid_gain")]
    kd: Annotated[float, _quantity("V*s/m", "pid_gain")]
    tolerance: Annotated[float, _quantity("m", "position_tolerance")] | None = None


class Axis(_Strict):
    motor: Motor
    sensor_gain: float
    sensor_offset: float
    travel: tuple[float, float]
    pid: Pid


class ThetaAxis(Axis):
    """The rotation: theta = sensor_gain * volts + sensor_offset (rad)."""

    sensor_gain: Annotated[float, _quantity("rad/V", "theta_sensor_gain")]
    sensor_offset: Angle = 0.0
    travel: AngleRange
    pid: ThetaPid


class XoaAxis(Axis):
    """The translation: xoa = sensor_gain * volts + sensor_offset (m)."""

    sensor_gain: Annotated[float, _quantity("m/V", "xoa_sensor_gain")]
    sensor_offset: Position
    travel: PositionRange
    pid: XoaPid

    @model_validator(mode="after")
    def _needs_radius(self) -> XoaAxis:
        if self.motor.radius is None:
            raise ValueError("xoa.motor.radius (the pinion's equivalent radius) is required")
        return self


class Geometry(_Strict):
    """Link dimensions and masses (seed Tables C.1, C.3)."""

    l1: Length
    l2: Length
    x_camera: Position
    xoa_home: Position
    m1: Mass
    m2: Mass
    m3: Mass
    izz2: Inertia


class Channels(_Strict):
    ai: tuple[Channel, Channel, Channel, Channel] = (0, 1, 2, 3)
    ao: tuple[Channel, Channel] = (0, 1)

    @model_validator(mode="after")
    def _distinct(self) -> Channels:
        # one channel read as two inputs (or driven as both motors) would feed one
        # joint's signal into the other's loop
        for name, channels in (("ai", self.ai), ("ao", self.ao)):
            if len(set(channels)) != len(channels):
                raise ValueError(
                    f"{name} = {list(channels)} names a channel twice; give distinct channels"
                )
        return self


class Daq(_Strict):
    ai_range: VoltRange
    ao_range: VoltRange
    ai_bits: Annotated[int, _count("bits")]
    ao_bits: Annotated[int, _count("bits")]
    input_mode: Literal["single-ended", "differential"] = "single-ended"
    amp_gain: AmpGain
    channels: Channels = Channels()


class Control(_Strict):
    period: Annotated[float, _quantity("s", "period")]
    move_time: Annotated[float, _quantity("s", "move_time")]
    stiction_ticks: Annotated[int, _count("stiction_ticks")]
    start_samples: Annotated[int, _count("start_samples")]
    settle_time: Annotated[float, _quantity("s", "settle_time")]
    derivatives: Literal["backward", "analytic"] = "backward"
    max_overruns_in_row: Annotated[int, _count("max_overruns_in_row")] = 3
    #: the move aborts when no tick has started for longer than this (written "50 ms")
    max_gap: Annotated[float, _quantity("s", "max_gap")] = 0.05

    @model_validator(mode="after")
    def _whole_ticks(self) -> Control:
        ticks = self.move_time / self.period
        if abs(ticks - round(ticks)) > 1e-6 or round(ticks) < 2:
            raise ValueError("move_time must be a whole number (at least 2) of control periods")
        return self

    @model_validator(mode="after")
    def _gap_above_periods(self) -> Control:
        # A tick up to a period late after one on time is a gap of two periods: normal.
        if self.max_gap < 2 * self.period:
            raise ValueError(
                f"max_gap must be at least two control periods "
                f"({2 * self.period * 1e3:g} ms); raise it or shorten the period"
            )
        return self


class DefaultMove(_Strict):
    """The picture point a move goes to when neither `--x` nor `--y` is given.

    TRQJOHN.C and TRQ94MAT.M had their set point written in the program and ran it with no
    arguments; a rig config carries it instead, as `[move]` with `x` and `y`.
    """

    x: Length
    y: Length


class RigConfig(_Strict):
    name: Annotated[str, AfterValidator(_name)]
    description: Annotated[str, _one_line(MAX_DESCRIPTION)] = ""
    board: Annotated[str, _one_line(MAX_BOARD_URL)] = "sim://"
    geometry: Geometry
    theta: ThetaAxis
    xoa: XoaAxis
    daq: Daq
    control: Control
    move: DefaultMove | None = None
    #: where it was loaded from, and the TOML as read, for the run record
    source: str = ""
    raw: dict[str, Any] = Field(default_factory=dict, repr=False)

    @model_validator(mode="after")
    def _travel_within_the_pots(self) -> RigConfig:
        # a joint beyond what its pot reads could never be seen there: the safety check
        # would trip on the sensor range before the travel limit it was meant to enforce
        low, high = self.daq.ai_range
        for name, axis in (("theta", self.theta), ("xoa", self.xoa)):
            ends = sorted(axis.sensor_gain * v + axis.sensor_offset for v in (low, high))
            if not ends[0] <= axis.travel[0] < axis.travel[1] <= ends[1]:
                unit = "rad" if name == "theta" else "m"
                raise ValueError(
                    f"{name}.travel [{axis.travel[0]:g}, {axis.travel[1]:g}] {unit} reaches "
                    f"beyond what its pot reads over daq.ai_range, [{ends[0]:g}, {ends[1]:g}] "
                    f"{unit}; narrow the travel or check sensor_gain and sensor_offset"
                )
        return self


def _first_error(exc: ValidationError, source: str) -> ConfigError:
    err = exc.errors()[0]
    key = ".".join(str(part) for part in err["loc"]) or None
    if err["type"] == "extra_forbidden":
        message = "unknown key; remove it or check its spelling"
    elif err["type"] == "missing":
        message = "missing; add it with its unit"
    else:
        message = str(err["msg"]).removeprefix("Value error, ")
    return ConfigError(message, key=key, source=source)


def validate_rig(data: Mapping[str, Any], source: str) -> RigConfig:
    """Validate a rig's TOML data; the first problem is raised as one `ConfigError` line."""
    try:
        rig = RigConfig.model_validate({**data, "source": source, "raw": dict(data)})
    except ValidationError as exc:
        # a ConfigError raised by a unit validator arrives here wrapped, with its key path
        raise _first_error(exc, source) from None
    for axis in ("theta", "xoa"):
        motor: Motor = getattr(rig, axis).motor
        mismatch = abs(motor.Kt - motor.Kb) / motor.Kb
        if mismatch > KT_KB_TOLERANCE:
            warnings.warn(
                f"{source}: {axis}.motor: Kt ({motor.Kt:.4g} N*m/A) and Kb "
                f"({motor.Kb:.4g} V*s/rad) differ by {mismatch:.0%} in SI; they should be equal",
                ConfigWarning,
                stacklevel=2,
            )
    return rig


PLANT_SECTIONS = {"geometry": None, "theta": {"motor"}, "xoa": {"motor"}}


def _merge_overlay(base: dict[str, Any], overlay: Mapping[str, Any], source: str) -> dict[str, Any]:
    merged = copy.deepcopy(base)
    for section, value in overlay.items():
        if section == "description":
            continue
        allowed = PLANT_SECTIONS.get(section, set())
        if section not in PLANT_SECTIONS or not isinstance(value, dict):
            raise ConfigError(
                "a plant overlay may only hold [geometry], [theta.motor] and [xoa.motor]",
                key=section,
                source=source,
            )
        if allowed is None:
            merged[section].update(value)
            continue
        for sub, table in value.items():
            if sub not in allowed or not isinstance(table, dict):
                raise ConfigError(
                    "a plant overlay may only hold [geometry], [theta.motor] and [xoa.motor]",
                    key=f"{section}.{sub}",
                    source=source,
                )
            merged[section][sub].update(table)
    return merged


def load_rig(name: str) -> RigConfig:
    """Load and validate a rig by name or path."""
    path = resolve_rig(name)
    return validate_rig(read_toml(path), str(path))


def with_plant(rig: RigConfig, overlay: str) -> RigConfig:
    """The rig as the plant overlay describes it (for the simulated plant)."""
    path = resolve_plant(overlay)
    merged = _merge_overlay(rig.raw, read_toml(path), str(path))
    return validate_rig(merged, f"{rig.source} + {path}")
