"""Quantities from configs and the command line: SI out, or one ConfigError line."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from prctl.errors import ConfigError
from prctl.units import cli_quantity, to_si

INCH = 0.0254


def length(text: str) -> float:
    return cli_quantity(text, bare_unit="in", si_unit="m", option="--x")


def test_bare_numbers_are_inches_and_units_are_converted() -> None:
    assert length("2") == pytest.approx(2 * INCH)
    assert length("3.5 mm") == pytest.approx(0.0035)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("*", "cannot read"),
        ("u/0", "cannot read"),
        ("(((", "cannot read"),
        ("1 s", "wrong dimension"),
        ("inf", "not a finite quantity"),
        ("nan mm", "not a finite quantity"),
        ("1e400 m", "not a finite quantity"),
    ],
)
def test_unreadable_or_non_finite_text_is_a_config_error(text: str, message: str) -> None:
    with pytest.raises(ConfigError, match=message) as info:
        length(text)
    assert str(info.value).startswith("--x: ")


def test_a_non_finite_config_number_is_refused() -> None:
    with pytest.raises(ConfigError, match="not a finite quantity"):
        to_si(math.inf, "dimensionless", key="gear_ratio")


@settings(max_examples=500, deadline=None)
@given(st.text(max_size=64) | st.from_regex(r"[0-9eE.+\-*/() a-z]{1,20}", fullmatch=True))
def test_any_text_is_a_finite_length_or_a_config_error(text: str) -> None:
    try:
        value = length(text)
    except ConfigError as exc:
        assert "\n" not in str(exc)
    else:
        assert math.isfinite(value)
