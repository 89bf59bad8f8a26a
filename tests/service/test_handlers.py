"""A move request's values read as the command line reads them, or a bad-request."""

from __future__ import annotations

import json

import pytest

from prctl import units
from prctl.config_bounds import MAX_MOVE_TIME_S
from prctl.service.handlers import parse_move, target_label
from prctl.service.protocol import MoveRequest, RequestError, parse_request
from prctl.units import MAX_LENGTH

IN = 0.0254


def request(**fields: str) -> MoveRequest:
    return MoveRequest(op="move", **({"x": "0.1378", "y": "0.1378"} | fields))


def test_json_numbers_are_in_the_default_units() -> None:
    line = json.dumps({"op": "move", "x": 0.1378, "y": 1, "move_time": 1.5}).encode()
    parsed = parse_request(line)
    assert isinstance(parsed, MoveRequest)
    target, move_time = parse_move(parsed)
    assert target.x_m == pytest.approx(0.1378 * IN)
    assert target.y_m == pytest.approx(IN)
    assert move_time == pytest.approx(1.5)
    assert target_label(target) == "x 0.1378 in (3.500 mm), y 1.0000 in (25.400 mm)"


def test_the_label_is_in_the_unit_given() -> None:
    target, _ = parse_move(request(x="3.5 mm", y="3 mm"))
    assert target_label(target) == "x 3.500 mm, y 3.000 mm"


def test_bare_numbers_are_inches_and_seconds_units_are_converted() -> None:
    target, move_time = parse_move(request(y="3.5 mm", move_time="1500ms"))
    assert target.x_m == pytest.approx(0.1378 * IN)
    assert target.y_m == pytest.approx(0.0035)
    assert move_time == pytest.approx(1.5)
    assert parse_move(request())[1] is None  # the rig's own move time


@pytest.mark.parametrize(
    ("fields", "message"),
    [
        ({"x": "inf"}, "x: cannot read 'inf' as a quantity"),
        ({"x": "9**9**9 in"}, "x: cannot read '9**9**9 in' as a quantity: '**' after the number"),
        ({"x": "10**1000000 in"}, "x: cannot read '10**1000000 in' as a quantity: '**'"),
        ({"x": "1e309 in"}, "x: cannot read '1e309 in' as a quantity: the number is not finite"),
        ({"y": "3 V"}, "y: '3 V' has the wrong dimension"),
        ({"move_time": "-1"}, "move_time: '-1' is outside"),
        ({"move_time": f"{MAX_MOVE_TIME_S + 1} s"}, "move_time: '61.0 s' is outside (0, 60 s]"),
    ],
)
def test_bad_values_are_one_line_bad_requests(fields: dict[str, str], message: str) -> None:
    with pytest.raises(RequestError) as info:
        parse_move(request(**fields))
    assert info.value.code == "bad-request"
    assert info.value.message.startswith(message)


@pytest.mark.parametrize(
    ("x", "message"),
    [
        ("1" * (MAX_LENGTH + 1), f"move.x: a quantity is 1 to {MAX_LENGTH} characters"),
        (True, 'move.x: give a string with its unit ("3.5 mm") or a number in the default unit'),
        ([1], 'move.x: give a string with its unit ("3.5 mm") or a number in the default unit'),
    ],
)
def test_the_request_s_shape_is_refused_before_any_unit_is_read(
    x: object, message: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    def no_units() -> None:
        raise AssertionError("a unit was read before the shape was checked")

    monkeypatch.setattr(units, "registry", no_units)
    monkeypatch.setattr(units, "parse_quantity", no_units)
    line = json.dumps({"op": "move", "x": x, "y": "0.1378"}).encode()
    with pytest.raises(RequestError) as info:
        parse_request(line)
    assert (info.value.code, info.value.message) == ("bad-request", message)


def test_a_quantity_of_the_longest_length_reaches_the_grammar() -> None:
    x = "0.1378" + " " * (MAX_LENGTH - 9) + "in"
    assert len(x) < MAX_LENGTH
    request = parse_request(json.dumps({"op": "move", "x": x, "y": "0.1378"}).encode())
    assert isinstance(request, MoveRequest)
    assert parse_move(request)[0].x_m == pytest.approx(0.1378 * IN)


def test_a_move_request_says_who_keeps_the_time_auto_unless_told() -> None:
    line = json.dumps({"op": "move", "x": 0.1, "y": 0.1, "pacing": "board"}).encode()
    parsed = parse_request(line)
    assert isinstance(parsed, MoveRequest) and parsed.pacing == "board"
    assert request().pacing == "auto"
    with pytest.raises(RequestError) as info:
        parse_request(json.dumps({"op": "move", "x": 0.1, "y": 0.1, "pacing": "fast"}).encode())
    assert info.value.code == "bad-request" and "pacing" in info.value.message
