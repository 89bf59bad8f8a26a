"""Rig configs: TOML files whose physical values carry units, validated into SI.

A rig name resolves through an explicit path, `$PRCTL_CONFIG_DIR`, `/etc/prctl`, then
the configs shipped inside the package. Plant overlays (`configs/plants/`) replace
motor and geometry values for the simulated plant only.
"""

from __future__ import annotations

import copy
import os
import re
import tomllib
import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Annotated, Any, Final, Literal

from pydantic import (
    AfterValidator,
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    ValidationError,
    model_validator,
)

from prctl.errors import ConfigError
from prctl.units import shown, to_si

ETC_DIR = Path("/etc/prctl")
KT_KB_TOLERANCE = 0.05


@dataclass(frozen=True)
class Bound:
    """An allowed closed range, in SI; `signed`: either sign, the range bounds the size."""

    low: float
    high: float
    signed: bool = False

    def check(self, value: float, unit: str) -> None:
        size = abs(value) if self.signed else value
        if not self.low <= size <= self.high:
            number = f"{value:.6g}" if isinstance(value, float) else shown(value)
            number += f" {unit}" if unit else ""
            raise ValueError(f"{number} is outside the allowed range {self.text(unit)}")

    def text(self, unit: str) -> str:
        interval = f"[{self.low:g}, {self.high:g}]{f' {unit}' if unit else ''}"
        return f"{interval} in size, either sign" if self.signed else interval


#: The sane bounds of every config value, in SI (the unit each is written in follows it).
#: Wide enough for any bench rig of this kind, narrow enough that a typo (`1e-300`, `inf`,
#: a unit off by 10**6) is refused by `check-config` instead of failing at run time. The
#: time bounds are the loop's: a 1-100 ms period, a move and a settle of at most 60 s
#: (the sample buffer is sized by them before the move) and at most 10 000 start samples.
#: the longest move anything accepts (a config, the command line, the service's API)
MAX_MOVE_TIME_S: Final = 60.0
BOUNDS: Final[dict[str, Bound]] = {
    "length": Bound(1e-4, 10.0),  # m: l1, l2
    "position": Bound(-10.0, 10.0),  # m: x_camera, xoa_home, xoa offset and travel
    "radius": Bound(1e-5, 1.0),  # m: the pinion's equivalent radius
    "angle": Bound(-100.0, 100.0),  # rad: theta offset and travel (a 10-turn pot is 63 rad)
    "mass": Bound(1e-6, 1e3),  # kg
    "inertia": Bound(1e-12, 1e2),  # kg*m**2
    "resistance": Bound(1e-3, 1e4),  # ohm
    "inductance": Bound(1e-7, 10.0),  # H
    "torque_constant": Bound(1e-6, 1e2),  # N*m/A
    "back_emf": Bound(1e-6, 1e2),  # V*s/rad
    "damping": Bound(0.0, 1e2),  # N*m*s/rad
    "friction": Bound(0.0, 1e3),  # N*m: Tc, Ts
    "stribeck_velocity": Bound(1e-4, 1e4),  # rad/s
    "supply": Bound(0.1, 1e3),  # V
    "peak_current": Bound(1e-4, 1e3),  # A
    "gear_ratio": Bound(1e-2, 1e5),  # motor turns per joint turn
    "theta_sensor_gain": Bound(1e-6, 1e2, signed=True),  # rad/V
    "xoa_sensor_gain": Bound(1e-9, 1.0, signed=True),  # m/V
    "pid_gain": Bound(0.0, 1e9),  # V per rad or m (per s, times s)
    "cutoff": Bound(0.1, 1e4),  # Hz: the PID's derivative filter
    "angle_tolerance": Bound(1e-7, 1.0),  # rad: where the settle counts theta as landed
    "position_tolerance": Bound(1e-9, 0.1),  # m: the same for xoa
    "volts": Bound(-100.0, 100.0),  # V: the A/D and D/A ranges
    "amp_gain": Bound(1e-2, 1e3),  # the amplifier's volts per D/A volt
    "bits": Bound(8, 24),  # the converters' resolution
    "channel": Bound(0, 255),
    "period": Bound(1e-3, 0.1),  # s
    "move_time": Bound(2e-3, MAX_MOVE_TIME_S),  # s
    "settle_time": Bound(0.0, 60.0),  # s
    "start_samples": Bound(1, 10_000),
    "stiction_ticks": Bound(0, 1_000),
    "max_overruns_in_row": Bound(1, 1_000),
}
#: a rig name becomes a directory name (the runs dir, the service's socket)
NAME_PATTERN = re.compile(r"[A-Za-z0-9_-][A-Za-z0-9._-]{0,63}")
NAME_RULE = "1 to 64 of A-Z a-z 0-9 . _ -, not starting with '.'"
MAX_DESCRIPTION = 500
MAX_BOARD_URL = 256
#: tables and arrays nested deeper than this are refused (the shipped configs use 3)
MAX_NESTING = 8
#: a config file larger than this is refused unread (the shipped ones are under 5 KiB)
MAX_CONFIG_BYTES = 64 * 1024
#: tomllib's dotted keys cost the square of their depth (`[a.a.a…]`, 30 000 deep, takes
#: seconds): a line is capped before tomllib sees it
MAX_LINE = 1024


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

    @model_validator(mode="after")
    def _whole_ticks(self) -> Control:
        ticks = self.move_time / self.period
        if abs(ticks - round(ticks)) > 1e-6 or round(ticks) < 2:
            raise ValueError("move_time must be a whole number (at least 2) of control periods")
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


def shipped_dir() -> Path:
    return Path(str(resources.files("prctl") / "configs"))


def _search_dirs() -> list[Path]:
    dirs = []
    env = os.environ.get("PRCTL_CONFIG_DIR")
    if env:
        dirs.append(Path(env))
    dirs += [ETC_DIR, shipped_dir()]
    return dirs


def _is_path(name: str) -> bool:
    return name.endswith(".toml") or os.sep in name or name.startswith(".")


def _is_file(path: Path) -> bool:
    """Whether `path` is a file; a name no file system takes (too long) is none."""
    try:
        return path.is_file()
    except OSError:
        return False


def resolve_rig(name: str) -> Path:
    """The file a rig name or path stands for."""
    if _is_path(name):
        path = Path(name)
        if not _is_file(path):
            raise ConfigError(f"no such rig config file {shown(name)}")
        return path
    for directory in _search_dirs():
        path = directory / f"{name}.toml"
        if _is_file(path):
            return path
    where = ", ".join(str(d) for d in _search_dirs())
    known = sorted(p.stem for p in shipped_dir().glob("*.toml"))
    raise ConfigError(
        f"unknown rig {shown(name)}: no such NAME.toml in {where}; shipped rigs: {', '.join(known)}"
    )


def resolve_plant(name: str) -> Path:
    """A plant overlay: a path, or the name of a file in the shipped `plants/`."""
    path = Path(name) if _is_path(name) else shipped_dir() / "plants" / f"{name}.toml"
    if not _is_file(path):
        known = sorted(p.stem for p in (shipped_dir() / "plants").glob("*.toml"))
        raise ConfigError(
            f"no such plant overlay {shown(name)}; shipped overlays: {', '.join(known)}"
        )
    return path


def read_toml(path: Path) -> dict[str, Any]:
    """A config file's TOML, refused in one line if too large, malformed or too deep."""
    try:
        with path.open("rb") as fh:
            text = fh.read(MAX_CONFIG_BYTES + 1)
    except OSError as exc:
        raise ConfigError(f"cannot read: {exc.strerror}", source=str(path)) from None
    if len(text) > MAX_CONFIG_BYTES:
        raise ConfigError(
            f"larger than {MAX_CONFIG_BYTES // 1024} KiB; a rig config is a few KiB",
            source=str(path),
        )
    longest = max(len(line) for line in text.splitlines() or [b""])
    if longest > MAX_LINE:
        raise ConfigError(
            f"a line of {longest} characters; lines are at most {MAX_LINE}", source=str(path)
        )
    too_deep = ConfigError(
        f"tables or arrays nested deeper than {MAX_NESTING} levels", source=str(path)
    )
    try:
        data = tomllib.loads(text.decode())
    except UnicodeDecodeError:
        raise ConfigError("not UTF-8 text", source=str(path)) from None
    except RecursionError:
        # tomllib recurses per level: a few hundred levels exhaust the stack
        raise too_deep from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"not valid TOML: {exc}", source=str(path)) from None
    if _depth(data) > MAX_NESTING:
        raise too_deep
    return data


def _depth(data: object) -> int:
    """How deeply `data`'s tables and arrays nest, walked without recursion."""
    deepest = 0
    stack: list[tuple[object, int]] = [(data, 1)]
    while stack:
        value, depth = stack.pop()
        if isinstance(value, dict):
            value = list(value.values())
        if isinstance(value, list):
            deepest = max(deepest, depth)
            stack.extend((child, depth + 1) for child in value)
    return deepest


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
