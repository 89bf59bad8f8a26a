"""Quantities with units in configs and on the command line, converted to SI.

pint's registry takes most of a second to build, so it is made on first use: `prctl
--help` never pays for it. Inside prctl every number is SI; a unit is never guessed.
"""

from __future__ import annotations

import functools
import math
from typing import TYPE_CHECKING

from prctl.errors import ConfigError

if TYPE_CHECKING:
    import pint


@functools.cache
def registry() -> pint.UnitRegistry[float]:
    import pint

    return pint.UnitRegistry()


@functools.cache
def _dimensionality(unit: str) -> object:
    return registry().Quantity(1.0, unit).dimensionality


def to_si(value: object, unit: str, *, key: str | None = None, source: str | None = None) -> float:
    """Parse `value` (a string such as "8.3711e-5 ozf*in*s**2") and return it in SI.

    `unit` is an SI unit of the expected dimension, e.g. "kg*m**2". A bare number is
    accepted only where `unit` is dimensionless: anything else must say its unit.
    """
    ureg = registry()
    if isinstance(value, bool):
        raise ConfigError(f"expected a quantity in {unit}, got {value!r}", key=key, source=source)
    if isinstance(value, int | float):
        if _dimensionality(unit) == ureg.dimensionless.dimensionality:
            return _finite(float(value), value, key, source)
        raise ConfigError(
            f'{value!r} has no unit; write it with its unit, e.g. "{value} {unit}"',
            key=key,
            source=source,
        )
    if not isinstance(value, str):
        raise ConfigError(f"expected a quantity string, got {value!r}", key=key, source=source)
    try:
        q: pint.Quantity[float] = ureg.Quantity(value)
    except Exception as exc:
        # pint evaluates the text as an expression: "u/0", "*" or an unclosed bracket
        # raise ZeroDivisionError, AssertionError or tokenize.TokenError, and none of
        # them may escape as a crash (the service parses request fields with this).
        raise ConfigError(
            f'cannot read {value!r} as a quantity ({exc}); write e.g. "1.5 {unit}"',
            key=key,
            source=source,
        ) from None
    if q.dimensionality != _dimensionality(unit):
        raise ConfigError(
            f"{value!r} has the wrong dimension: expected something convertible to {unit}",
            key=key,
            source=source,
        )
    return _finite(float(q.to(unit).magnitude), value, key, source)


def _finite(si: float, value: object, key: str | None, source: str | None) -> float:
    if not math.isfinite(si):
        raise ConfigError(f"{value!r} is not a finite quantity", key=key, source=source)
    return si


def from_si(value: float, unit: str) -> float:
    """Express an SI value in `unit` (for the legacy files and the thesis's tables)."""
    ureg = registry()
    base = ureg.Quantity(1.0, unit).to_base_units()
    return value / float(base.magnitude)


def cli_quantity(text: str, *, bare_unit: str, si_unit: str, option: str) -> float:
    """A command-line value: bare numbers are in `bare_unit` (inches, radians, seconds)."""
    try:
        number = float(text)
    except ValueError:
        return to_si(text, si_unit, key=option)
    if not math.isfinite(number):
        raise ConfigError(f"{text!r} is not a finite quantity", key=option)
    return to_si(f"{number!r} {bare_unit}", si_unit, key=option)
