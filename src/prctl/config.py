"""Rig configs: TOML files whose physical values carry units, validated into SI.

A rig name resolves through an explicit path, `$PRCTL_CONFIG_DIR`, `/etc/prctl`, then
the configs shipped inside the package. Plant overlays (`configs/plants/`) replace
motor and geometry values for the simulated plant only.
"""

from __future__ import annotations

import copy
import os
import tomllib
import warnings
from collections.abc import Callable, Mapping
from importlib import resources
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, ValidationError, model_validator

from prctl.errors import ConfigError
from prctl.units import to_si

ETC_DIR = Path("/etc/prctl")
KT_KB_TOLERANCE = 0.05


class ConfigWarning(UserWarning):
    """A config is valid but suspicious (e.g. Kt and Kb disagree in SI)."""


def _si(unit: str) -> Callable[[object], float]:
    def convert(value: object) -> float:
        return to_si(value, unit)

    return convert


def _si_pair(unit: str) -> Callable[[object], tuple[float, float]]:
    def convert(value: object) -> tuple[float, float]:
        if not isinstance(value, list | tuple) or len(value) != 2:
            raise ValueError(f'expected [low, high], e.g. ["-1 {unit}", "1 {unit}"]')
        low, high = (to_si(v, unit) for v in value)
        if not low < high:
            raise ValueError(f"expected low < high, got {value!r}")
        return (low, high)

    return convert


Length = Annotated[float, BeforeValidator(_si("m"))]
PositiveLength = Annotated[float, BeforeValidator(_si("m")), Field(gt=0)]
Mass = Annotated[float, BeforeValidator(_si("kg")), Field(gt=0)]
Inertia = Annotated[float, BeforeValidator(_si("kg*m**2")), Field(gt=0)]
Resistance = Annotated[float, BeforeValidator(_si("ohm")), Field(gt=0)]
Inductance = Annotated[float, BeforeValidator(_si("H")), Field(gt=0)]
TorqueConstant = Annotated[float, BeforeValidator(_si("N*m/A")), Field(gt=0)]
BackEmf = Annotated[float, BeforeValidator(_si("V*s/rad")), Field(gt=0)]
Damping = Annotated[float, BeforeValidator(_si("N*m*s/rad")), Field(ge=0)]
Torque = Annotated[float, BeforeValidator(_si("N*m")), Field(ge=0)]
AngularSpeed = Annotated[float, BeforeValidator(_si("rad/s")), Field(gt=0)]
Voltage = Annotated[float, BeforeValidator(_si("V")), Field(gt=0)]
Current = Annotated[float, BeforeValidator(_si("A")), Field(gt=0)]
Duration = Annotated[float, BeforeValidator(_si("s")), Field(gt=0)]
NonNegativeDuration = Annotated[float, BeforeValidator(_si("s")), Field(ge=0)]
Angle = Annotated[float, BeforeValidator(_si("rad"))]
AngleRange = Annotated[tuple[float, float], BeforeValidator(_si_pair("rad"))]
LengthRange = Annotated[tuple[float, float], BeforeValidator(_si_pair("m"))]
VoltRange = Annotated[tuple[float, float], BeforeValidator(_si_pair("V"))]


def _gain(unit: str) -> Any:
    return BeforeValidator(_si(unit))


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
    Tc: Torque
    Ts: Torque
    gear_ratio: float = Field(gt=0)
    radius: PositiveLength | None = None
    stribeck_velocity: AngularSpeed = 1.0
    supply: Voltage = 24.0
    peak_current: Current | None = None

    @model_validator(mode="after")
    def _static_at_least_coulomb(self) -> Motor:
        if self.Ts < self.Tc:
            raise ValueError("Ts (static friction) must be at least Tc (Coulomb friction)")
        return self


class Pid(_Strict):
    """Feedback gains on the joint error, in motor volts (before the amplifier's 1/2)."""

    kp: float
    ki: float
    kd: float


class ThetaPid(Pid):
    kp: Annotated[float, _gain("V/rad"), Field(ge=0)]
    ki: Annotated[float, _gain("V/(rad*s)"), Field(ge=0)]
    kd: Annotated[float, _gain("V*s/rad"), Field(ge=0)]


class XoaPid(Pid):
    kp: Annotated[float, _gain("V/m"), Field(ge=0)]
    ki: Annotated[float, _gain("V/(m*s)"), Field(ge=0)]
    kd: Annotated[float, _gain("V*s/m"), Field(ge=0)]


class Axis(_Strict):
    motor: Motor
    sensor_gain: float
    sensor_offset: float
    travel: tuple[float, float]
    pid: Pid


class ThetaAxis(Axis):
    """The rotation: theta = sensor_gain * volts + sensor_offset (rad)."""

    sensor_gain: Annotated[float, _gain("rad/V")]
    sensor_offset: Angle = 0.0
    travel: AngleRange
    pid: ThetaPid


class XoaAxis(Axis):
    """The translation: xoa = sensor_gain * volts + sensor_offset (m)."""

    sensor_gain: Annotated[float, _gain("m/V")]
    sensor_offset: Length
    travel: LengthRange
    pid: XoaPid

    @model_validator(mode="after")
    def _needs_radius(self) -> XoaAxis:
        if self.motor.radius is None:
            raise ValueError("xoa.motor.radius (the pinion's equivalent radius) is required")
        return self


class Geometry(_Strict):
    """Link dimensions and masses (seed Tables C.1, C.3)."""

    l1: PositiveLength
    l2: PositiveLength
    x_camera: Length
    xoa_home: Length
    m1: Mass
    m2: Mass
    m3: Mass
    izz2: Inertia


class Channels(_Strict):
    ai: tuple[int, int, int, int] = (0, 1, 2, 3)
    ao: tuple[int, int] = (0, 1)


class Daq(_Strict):
    ai_range: VoltRange
    ao_range: VoltRange
    ai_bits: int = Field(ge=8, le=24)
    ao_bits: int = Field(ge=8, le=24)
    input_mode: Literal["single-ended", "differential"] = "single-ended"
    amp_gain: float = Field(gt=0)
    channels: Channels = Channels()


class Control(_Strict):
    period: Duration
    move_time: Duration
    stiction_ticks: int = Field(ge=0)
    start_samples: int = Field(ge=1)
    settle_time: NonNegativeDuration
    derivatives: Literal["backward", "analytic"] = "backward"
    max_overruns_in_row: int = Field(default=3, ge=1)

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
    name: str
    description: str = ""
    board: str = "sim://"
    geometry: Geometry
    theta: ThetaAxis
    xoa: XoaAxis
    daq: Daq
    control: Control
    move: DefaultMove | None = None
    #: where it was loaded from, and the TOML as read, for the run record
    source: str = ""
    raw: dict[str, Any] = Field(default_factory=dict, repr=False)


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


def resolve_rig(name: str) -> Path:
    """The file a rig name or path stands for."""
    if _is_path(name):
        path = Path(name)
        if not path.is_file():
            raise ConfigError(f"no such rig config file {name!r}")
        return path
    for directory in _search_dirs():
        path = directory / f"{name}.toml"
        if path.is_file():
            return path
    where = ", ".join(str(d) for d in _search_dirs())
    known = sorted(p.stem for p in shipped_dir().glob("*.toml"))
    raise ConfigError(
        f"unknown rig {name!r}: no {name}.toml in {where}; shipped rigs: {', '.join(known)}"
    )


def resolve_plant(name: str) -> Path:
    """A plant overlay: a path, or the name of a file in the shipped `plants/`."""
    path = Path(name) if _is_path(name) else shipped_dir() / "plants" / f"{name}.toml"
    if not path.is_file():
        known = sorted(p.stem for p in (shipped_dir() / "plants").glob("*.toml"))
        raise ConfigError(f"no such plant overlay {name!r}; shipped overlays: {', '.join(known)}")
    return path


def read_toml(path: Path) -> dict[str, Any]:
    try:
        with path.open("rb") as fh:
            return tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"not valid TOML: {exc}", source=str(path)) from None
    except OSError as exc:
        raise ConfigError(f"cannot read: {exc.strerror}", source=str(path)) from None


def _first_error(exc: ValidationError, source: str) -> ConfigError:
    err = exc.errors()[0]
    key = ".".join(str(part) for part in err["loc"]) or "(top level)"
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
