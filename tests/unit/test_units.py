"""The quantity grammar: SI out, or one ConfigError line, in bounded time, never pint's eval."""

from __future__ import annotations

import math
import time

import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from prctl.errors import ConfigError
from prctl.units import MAX_LENGTH, cli_quantity, from_si, registry, to_si

INCH = 0.0254
OZF_IN_S2 = 0.0254 * 0.27801385095378125  # kg*m**2 in one ozf*in*s**2


def length(text: str) -> float:
    return cli_quantity(text, bare_unit="in", si_unit="m", option="--x")


@pytest.fixture(scope="module", autouse=True)
def _registry_built() -> None:
    """Build pint's registry once, so that the timed tests and fuzz deadlines time parsing."""
    registry()


@pytest.mark.parametrize(
    ("text", "metres"),
    [
        ("2", 2 * INCH),
        ("+2", 2 * INCH),
        ("-0.5", -0.5 * INCH),
        (".5", 0.5 * INCH),
        ("1.", INCH),
        ("1e-3 m", 1e-3),
        ("2.5E+2 mm", 0.25),
        ("3.5 mm", 0.0035),
        ("3.5mm", 0.0035),
        ("  3.5 mm  ", 0.0035),
        ("1 µm", 1e-6),
        ("1 inches", INCH),
        ("2 m**2/m", 2.0),
        ("2 m^2 / m", 2.0),
        ("1 m*s/s", 1.0),
        ("1 m/(s/s)", 1.0),
        ("4 (m**-1)**-1", 4.0),
    ],
)
def test_the_grammar_reads_numbers_and_unit_expressions(text: str, metres: float) -> None:
    assert length(text) == pytest.approx(metres, rel=1e-12)


def test_config_units_convert_to_si_and_back() -> None:
    assert to_si("8.3711e-5 ozf*in*s**2", "kg*m**2") == pytest.approx(8.3711e-5 * OZF_IN_S2)
    assert to_si("1.0e-5 ozf*in/(rad/s)", "N*m*s/rad") == pytest.approx(1e-5 * OZF_IN_S2, rel=1e-9)
    assert to_si(420.3, "dimensionless") == 420.3
    assert to_si("420.3", "dimensionless") == 420.3
    assert from_si(to_si("3 ozf*in*s/rad", "N*m*s/rad"), "ozf*in*s/rad") == pytest.approx(3.0)


@pytest.mark.parametrize(
    ("text", "reason"),
    [
        # arithmetic pint would evaluate: a hang, a traceback, a 30 s parse
        ("9**9**9 in", r"'\*\*' after the number: no arithmetic"),
        ("10**1000000 in", "no arithmetic"),
        ("10**3000000 in", "no arithmetic"),
        ("2*3 in", "'*' after the number: no arithmetic"),
        ("1/0 in", "no arithmetic"),
        ("1+1 in", "unexpected '\\+1' after a unit|unexpected"),
        ("(1) in", "does not start with a decimal number"),
        ("x" * 65536, f"longer than {MAX_LENGTH} characters"),
        ("1 " + "m*" * 40 + "m", f"longer than {MAX_LENGTH} characters"),
        # numbers
        ("in", "does not start with a decimal number"),
        ("inf", "does not start with a decimal number"),
        ("nan mm", "does not start with a decimal number"),
        ("0x10 in", "unexpected 'in' after a unit"),
        ("1_000 in", "unexpected"),
        ("1e309 in", "not finite"),
        # unit expressions
        ("1 m**5", "power 5 is outside -4..4"),
        ("1 m**99999999999", "power 99999999999 is outside"),
        ("1 m**9**9", "power 9 is outside"),
        ("1 m**x", "a power must be a whole number"),
        ("1 m**2.5", "unexpected"),
        ("1 N m", "unexpected 'm' after a unit; join unit names with \\* or /"),
        ("1 m*", "ends where a unit name is expected"),
        ("1 (m", "a '\\(' is not closed"),
        ("1 m)", "unexpected '\\)' after a unit"),
        ("1 ((((m))))", "parentheses nested deeper than 3"),
        ("1 m\n", r"unexpected '\\n'"),
        ("1\tm", r"unexpected '\\t'"),
        ("1 m;import os", "unexpected ';'"),
        ("1 __class__", "unexpected '_'"),
        ("1 furlongz", "unknown unit 'furlongz'"),
        ("1 degC", "'degC' is an offset scale"),
        # names pint defines as bare numbers: `1 pi*m` would be 3.14 m
        ("1 pi*m", "'pi' is the number 3.14159, not a unit"),
        ("1 π*m", "'π' is the number 3.14159, not a unit"),
        ("1 m*kpi", "'kpi' is the number 3141.59, not a unit"),
        ("1 percent*m", "'percent' is the number 0.01, not a unit"),
        ("1 ppm*m", "'ppm' is the number 1e-06, not a unit"),
        ("1 m/permille", "'permille' is the number 0.001, not a unit"),
        ("1 eulers_number*m", "'eulers_number' is the number 2.71828"),
        ("1 avogadro_number*m", "'avogadro_number' is the number 6.02214e\\+23"),
        ("1 dozen*m", "unknown unit 'dozen'"),
        ("1 gross*m", "unknown unit 'gross'"),
        ("1 s", "wrong dimension"),
        ("1 m**-1*m", "wrong dimension"),
    ],
)
def test_anything_else_is_one_config_error_line(text: str, reason: str) -> None:
    with pytest.raises(ConfigError, match=reason) as info:
        length(text)
    message = str(info.value)
    assert message.startswith("--x: ")
    assert "\n" not in message
    assert len(message) < 300


@pytest.mark.parametrize("text", ["50 percent", "3 pi", "1e6 ppm"])
def test_a_number_in_disguise_is_refused_where_a_bare_number_is_read(text: str) -> None:
    with pytest.raises(ConfigError, match=r"gear_ratio: .* is the number .*, not a unit"):
        to_si(text, "dimensionless", key="gear_ratio")


@pytest.mark.parametrize(
    ("text", "si", "unit"),
    [
        ("90 deg", math.pi / 2, "rad"),
        ("1 rad", 1.0, "rad"),
        ("1 turn", 2 * math.pi, "rad"),
        ("60 rpm", 2 * math.pi, "rad/s"),
        ("2 dimensionless", 2.0, "dimensionless"),
    ],
)
def test_angles_and_dimensionless_itself_are_units(text: str, si: float, unit: str) -> None:
    """pint counts an angle dimensionless too, but it reduces to radians, not to a number."""
    assert to_si(text, unit) == pytest.approx(si, rel=1e-12)


def test_a_toml_number_without_a_unit_is_refused_where_a_unit_is_needed() -> None:
    with pytest.raises(ConfigError, match=r'R: 23.25 has no unit; .*"23.25 ohm"'):
        to_si(23.25, "ohm", key="R")
    with pytest.raises(ConfigError, match=r"R: '23.25' has no unit"):
        to_si("23.25", "ohm", key="R")


@pytest.mark.parametrize("value", [math.inf, -math.inf, math.nan, 10**400, "1e309"])
def test_a_non_finite_config_number_is_refused(value: object) -> None:
    with pytest.raises(ConfigError, match=r"gear_ratio: .*finite") as info:
        to_si(value, "dimensionless", key="gear_ratio")
    assert len(str(info.value)) < 200


@pytest.mark.parametrize("value", [True, None, [1, 2], {"a": 1}])
def test_a_value_of_the_wrong_type_is_refused(value: object) -> None:
    with pytest.raises(ConfigError, match=r'expected a quantity string such as "1.5 ohm"'):
        to_si(value, "ohm")


def test_hostile_text_is_refused_in_microseconds() -> None:
    """A generous bound (2 ms a text on a loaded machine); the figures: bench_units.py."""
    hostile = ["9**9**9 in", "10**3000000 in", "x" * 65536, "1 " + "(" * 30, "1 m**99999"]
    start = time.perf_counter()
    for _ in range(200):
        for text in hostile:
            with pytest.raises(ConfigError):
                length(text)
    assert (time.perf_counter() - start) / (200 * len(hostile)) < 2e-3


_NAMES = ["m", "in", "mm", "s", "ms", "kg", "ozf", "N", "V", "A", "ohm", "rad", "deg", "H"]


@st.composite
def _unit_expressions(draw: st.DrawFn, depth: int = 0) -> str:
    """Unit expressions of the grammar: names, powers, `*`, `/` and parentheses."""
    terms = []
    for _ in range(draw(st.integers(1, 3))):
        if depth < 2 and draw(st.booleans()):
            term = f"({draw(_unit_expressions(depth + 1))})"
        else:
            term = draw(st.sampled_from(_NAMES))
        if draw(st.booleans()):
            power = draw(st.integers(-3, 3).filter(bool))
            term += draw(st.sampled_from(["**", "^"])) + str(power)
        terms.append(term)
    ops = [draw(st.sampled_from(["*", "/", " * ", " / "])) for _ in terms[1:]]
    return terms[0] + "".join(op + term for op, term in zip(ops, terms[1:], strict=True))


@settings(max_examples=300)
@given(
    st.floats(min_value=-1e6, max_value=1e6, allow_nan=False).filter(lambda v: v != 0),
    _unit_expressions(),
)
def test_the_grammar_agrees_with_pint_on_what_it_reads(number: float, unit: str) -> None:
    """Differential: pint evaluates this small, trusted text itself; the grammar must agree."""
    text = f"{number!r} {unit}"
    assume(len(text) <= MAX_LENGTH)
    expected = registry().Quantity(number, registry().parse_units(unit)).to_base_units()
    powers = {name: round(p.real) for name, p in expected.unit_items()}
    assume(all(abs(power) <= 4 for power in powers.values()))
    symbols = [f"{registry().get_symbol(name)}**{p}" for name, p in powers.items()]
    si_unit = "*".join(symbols) or "dimensionless"
    assert to_si(text, si_unit) == pytest.approx(expected.magnitude, rel=1e-9)


_TOKENS = ["1", "-2.5e3", "9", "**", "^", "*", "/", "(", ")", " ", "m", "in", "s", "x", "e"]


@settings(max_examples=500)
@given(
    st.text(max_size=100)
    | st.lists(st.sampled_from(_TOKENS), max_size=30).map("".join)
    | st.from_regex(r"[0-9eE.+\-*/^() a-zµ]{1,70}", fullmatch=True)
)
def test_any_text_is_a_finite_length_or_one_config_error_line(text: str) -> None:
    try:
        value = length(text)
    except ConfigError as exc:
        assert "\n" not in str(exc)
        assert len(str(exc)) < 300
    else:
        assert math.isfinite(value)
