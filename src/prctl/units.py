"""Quantities with units in configs, on the command line, in board URLs and the API, to SI.

Every quantity text goes through one strict grammar, checked here before pint sees any of
it: a decimal number (sign, point, exponent), then optionally a unit expression of unit
names joined by `*` and `/`, with parentheses and small integer powers (`**2`, `^-1`):

    quantity := number [unit]          number := [+-] digits [. digits] [(e|E) [+-] digits]
    unit     := term (("*" | "/") term)*
    term     := (NAME | "(" unit ")") [("**" | "^") [+-] digits]

Nothing else is evaluated, because pint evaluates its text as arithmetic: `9**9**9 in`
computes a number with hundreds of millions of digits (a hang), `10**3000000 in` a
traceback. Here the text is at most `MAX_LENGTH` characters and a power at most
`MAX_POWER`, so reading one costs microseconds; pint is handed only single unit names
that matched the grammar, and a unit expression's SI factor is cached. Results must be
finite (`1e309 in` is refused). A name pint defines as a bare number (`pi`, `percent`,
`ppm`) is refused too: `1 pi*m` would be 3.14 m.

pint's import and registry take most of a second, so pint is only asked about units it
has not already answered for: `prctl.unit_table` holds its answers (factor and
dimensions) for every unit expression of the shipped configs and of the code itself,
made by `scripts/unit_table.py` and checked against pint by tests/unit/test_unit_table.py.
A shipped rig, `prctl --help`, a move on `sim://` never import pint; a config with other
units pays for it once. Inside prctl every number is SI; a unit is never guessed.
"""

from __future__ import annotations

import functools
import math
import re
from typing import TYPE_CHECKING, cast

from prctl.errors import ConfigError
from prctl.text import shown
from prctl.unit_table import SI_FACTORS

if TYPE_CHECKING:
    import pint

#: longest quantity text read (the longest shipped one, `8.3711e-5 ozf*in*s**2`, is 21)
MAX_LENGTH = 64
#: largest |power| a unit may be raised to (`s**2` in a moment of inertia)
MAX_POWER = 4
#: deepest parentheses in a unit expression (`ozf*in/(rad/s)` needs one level)
MAX_DEPTH = 3

_NUMBER = re.compile(r" *([+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?) *")
# a unit name is a word that starts with a letter (so `µm` and `Ω` too), never a digit;
# the only white space is the space (no tabs or line breaks in a one-line value)
_TOKEN = re.compile(r" *(?:(?P<name>[^\W\d_]\w*)|(?P<op>\*\*|[*/^()])|(?P<int>[+-]?[0-9]+)) *")

#: a unit expression reduced to its names and their total powers, in order of appearance
Factors = tuple[tuple[str, int], ...]
#: a unit's dimensions as pint names them, sorted: (("[length]", 1.0), ("[time]", -1.0))
Dimensions = tuple[tuple[str, float], ...]


class GrammarError(ValueError):
    """Why a text is not a quantity (without the text: the caller quotes it)."""


def parse_quantity(text: str) -> tuple[float, Factors | None]:
    """The number and the unit expression of `text`; `None` for a bare number.

    Pure text work, no pint: raises `GrammarError` (a `ValueError`) with a one-line reason.
    """
    if len(text) > MAX_LENGTH:
        raise GrammarError(f"longer than {MAX_LENGTH} characters")
    number = _NUMBER.match(text)
    if number is None:
        raise GrammarError("it does not start with a decimal number")
    value = float(number.group(1))
    if not math.isfinite(value):
        raise GrammarError("the number is not finite")
    rest = text[number.end() :]
    if not rest:
        return value, None
    tokens = _tokens(rest)
    if tokens[0][0] == "op":
        raise GrammarError(f"{tokens[0][1]!r} after the number: no arithmetic is read, only a unit")
    factors, end = _unit(tokens, 0, 0)
    if end != len(tokens):
        kind, token = tokens[end]
        raise GrammarError(
            f"unexpected {token!r} after a unit"
            + ("; join unit names with * or /" if kind in ("name", "(") else "")
        )
    return value, tuple(factors.items())


def _tokens(text: str) -> list[tuple[str, str]]:
    tokens: list[tuple[str, str]] = []
    pos = 0
    while pos < len(text):
        match = _TOKEN.match(text, pos)
        if match is None or match.end() == pos:
            raise GrammarError(
                f"unexpected {text[pos]!r}: only a number then unit names with *, /, "
                f"(), and powers ** or ^ up to {MAX_POWER} are read"
            )
        kind = match.lastgroup or ""
        token = match.group(kind)
        tokens.append((token if kind == "op" and token in "()" else kind, token))
        pos = match.end()
    return tokens


def _unit(tokens: list[tuple[str, str]], at: int, depth: int) -> tuple[dict[str, int], int]:
    """`unit` from token `at`: its factors and the index after it."""
    factors, at = _term(tokens, at, depth)
    while at < len(tokens) and tokens[at][1] in ("*", "/"):
        sign = 1 if tokens[at][1] == "*" else -1
        more, at = _term(tokens, at + 1, depth)
        for name, power in more.items():
            factors[name] = factors.get(name, 0) + sign * power
    # `m/m` cancels: pint itself trips over a unit raised to 0
    return {name: power for name, power in factors.items() if power}, at


def _term(tokens: list[tuple[str, str]], at: int, depth: int) -> tuple[dict[str, int], int]:
    if at >= len(tokens):
        raise GrammarError("a unit expression ends where a unit name is expected")
    kind, token = tokens[at]
    if kind == "name":
        factors, at = {token: 1}, at + 1
    elif kind == "(":
        if depth >= MAX_DEPTH:
            raise GrammarError(f"parentheses nested deeper than {MAX_DEPTH}")
        factors, at = _unit(tokens, at + 1, depth + 1)
        if at >= len(tokens) or tokens[at][0] != ")":
            raise GrammarError("a '(' is not closed")
        at += 1
    else:
        raise GrammarError(f"unexpected {token!r} where a unit name is expected")
    if at < len(tokens) and tokens[at][1] in ("**", "^"):
        if at + 1 >= len(tokens) or tokens[at + 1][0] != "int":
            raise GrammarError("a power must be a whole number, e.g. s**2")
        power = int(tokens[at + 1][1])
        if abs(power) > MAX_POWER:
            raise GrammarError(f"power {power} is outside -{MAX_POWER}..{MAX_POWER}")
        factors = {name: p * power for name, p in factors.items()}
        at += 2
    return factors, at


@functools.cache
def registry() -> pint.UnitRegistry[float]:
    import pint

    return pint.UnitRegistry()


def _si_factor(factors: Factors) -> tuple[float, Dimensions]:
    """The SI value of one of `factors`' unit, and its dimensions.

    From the table pint made of the shipped configs' and the code's own units
    (`prctl.unit_table`), else from pint, which is then imported and its registry built.
    """
    known = SI_FACTORS.get(factors)
    return known if known is not None else _pint_si_factor(factors)


@functools.lru_cache(maxsize=1024)
def _pint_si_factor(factors: Factors) -> tuple[float, Dimensions]:
    """`_si_factor` by pint: each name reaches pint alone; pint never sees an operator or a
    number from the text."""
    ureg = registry()
    unit = ureg.dimensionless
    for name, power in factors:
        try:
            named = ureg.Unit(name)
        except Exception:
            raise GrammarError(f"unknown unit {name!r}") from None
        if ureg.Quantity(0.0, named).to_base_units().magnitude != 0:
            # degC, degF: an offset scale is not a factor, and cannot be multiplied
            raise GrammarError(f"{name!r} is an offset scale; use kelvin or delta_{name}")
        number = _pure_number(ureg, named)
        if number is not None:
            raise GrammarError(
                f"{name!r} is the number {number:g}, not a unit (fold it into the number)"
            )
        unit = unit * named**power
    base = ureg.Quantity(1.0, unit).to_base_units()
    dimensions = tuple(
        sorted((str(d), float(cast(float, p))) for d, p in base.dimensionality.items())
    )
    return float(base.magnitude), dimensions


def _pure_number(ureg: pint.UnitRegistry[float], unit: pint.Unit) -> float | None:
    """The factor of a unit that is only a number (`pi`, `percent`, `ppm`), else None.

    pint defines such names as dimensionless with a factor, so `1 pi*m` would be 3.14 m.
    Angles stay: they reduce to radians, not to nothing, and `dimensionless` is 1.
    """
    root = ureg.Quantity(1.0, unit).to_root_units()
    if root.unitless and root.magnitude != 1:
        return float(root.magnitude)
    return None


def _target(unit: str) -> tuple[float, Dimensions]:
    """An SI (or thesis) unit written in prctl's code, read by the same grammar."""
    _, factors = parse_quantity(f"1 {unit}")
    return _si_factor(factors or ())


def to_si(value: object, unit: str, *, key: str | None = None, source: str | None = None) -> float:
    """Read `value` (a string such as "8.3711e-5 ozf*in*s**2") and return it in SI.

    `unit` is an SI unit of the expected dimension, e.g. "kg*m**2". A bare number (a TOML
    number, or a string without a unit) is accepted only where `unit` is "dimensionless"
    (a ratio, a gain): anything else, an angle in radians included, must say its unit.
    """
    if isinstance(value, bool) or not isinstance(value, int | float | str):
        raise ConfigError(
            f'expected a quantity string such as "1.5 {unit}", got {shown(value)}',
            key=key,
            source=source,
        )
    if not isinstance(value, str):
        return _convert(_number(value, key, source), None, value, unit, key, source)
    number, factors = _read(value, unit, key, source)
    return _convert(number, factors, value, unit, key, source)


def cli_quantity(text: str, *, bare_unit: str, si_unit: str, option: str) -> float:
    """A command-line, URL or API value: bare numbers are in `bare_unit` (in, rad, s)."""
    number, factors = _read(text, bare_unit, option, None)
    if factors is None:
        _, factors = parse_quantity(f"1 {bare_unit}")
    return _convert(number, factors, text, si_unit, option, None)


def _read(
    text: str, example_unit: str, key: str | None, source: str | None
) -> tuple[float, Factors | None]:
    try:
        return parse_quantity(text)
    except GrammarError as exc:
        raise ConfigError(
            f'cannot read {shown(text)} as a quantity: {exc}; write e.g. "1.5 {example_unit}"',
            key=key,
            source=source,
        ) from None


def _convert(
    number: float,
    factors: Factors | None,
    value: object,
    unit: str,
    key: str | None,
    source: str | None,
) -> float:
    """`number` of the unit `factors` in SI `unit`, if the dimensions agree."""
    factor, dimensionality = _target(unit)
    if factors is None:
        # pint counts radians dimensionless, but a bare angle is as ambiguous as a bare
        # length (rad or deg?): it must say its unit like every other dimension
        if unit != "dimensionless":
            raise ConfigError(
                f'{shown(value)} has no unit; write it with its unit, e.g. "{value} {unit}"',
                key=key,
                source=source,
            )
        factors = ()
    try:
        given, given_dimensionality = _si_factor(factors)
    except GrammarError as exc:
        raise ConfigError(
            f'cannot read {shown(value)} as a quantity: {exc}; write e.g. "1.5 {unit}"',
            key=key,
            source=source,
        ) from None
    if given_dimensionality != dimensionality:
        raise ConfigError(
            f"{shown(value)} has the wrong dimension: expected something convertible to {unit}",
            key=key,
            source=source,
        )
    return _finite(number * given / factor, value, key, source)


def _number(value: int | float, key: str | None, source: str | None) -> float:
    try:
        return float(value)
    except OverflowError:  # a TOML integer of hundreds of digits
        raise ConfigError(
            f"{shown(value)} is not a finite quantity", key=key, source=source
        ) from None


def _finite(si: float, value: object, key: str | None, source: str | None) -> float:
    if not math.isfinite(si):
        raise ConfigError(f"{shown(value)} is not a finite quantity", key=key, source=source)
    return si


def from_si(value: float, unit: str) -> float:
    """Express an SI value in `unit` (for the legacy files and the thesis's tables)."""
    return value / _target(unit)[0]


#: the length unit an operator is shown when they typed a bare number (the CLI's default)
DEFAULT_LENGTH_UNIT = "in"


#: the finest length shown in the operator's unit
SHOWN_RESOLUTION_M = 10e-6


def typed_length_unit(text: str | None) -> str:
    """The unit a length was typed in (`3.5 mm` -> `mm`), to show results the same way.

    A bare number, or anything but one plain unit name, falls back to inches.
    """
    try:
        _, factors = parse_quantity(text or "")
    except GrammarError:
        return DEFAULT_LENGTH_UNIT
    if factors is None or len(factors) != 1 or factors[0][1] != 1:
        return DEFAULT_LENGTH_UNIT
    name = factors[0][0]
    try:
        return name if _si_factor(factors)[1] == _target("m")[1] else DEFAULT_LENGTH_UNIT
    except GrammarError:
        return DEFAULT_LENGTH_UNIT


def shown_length(metres: float, unit: str = DEFAULT_LENGTH_UNIT) -> str:
    """A length for a person, `0.1378 in (3.500 mm)`: in `unit` to 10 µm (the A/D resolves
    tens of micrometres, more digits are noise), then in SI's mm to the micrometre."""
    if not math.isfinite(metres):
        return "n/a"
    si = f"{round(metres * 1e3, 3) + 0.0:.3f} mm"  # rounded, + 0.0: no "-0.000"
    if unit == "mm":
        return si
    per_unit = _target(unit)[0]
    decimals = max(0, math.ceil(-math.log10(SHOWN_RESOLUTION_M / per_unit)))
    return f"{round(metres / per_unit, decimals) + 0.0:.{decimals}f} {unit} ({si})"
