"""Which MCC device a uldaq:// URL names (prctl.boards.mcc.selection), on plain inventories."""

from __future__ import annotations

import re

import pytest

from prctl.boards import parse_board_url
from prctl.boards.mcc.selection import Listed, select_device
from prctl.errors import BoardOpenError, BoardUrlError

THREE = [
    Listed(0, "USB-1608GX-2AO", "AAA111"),
    Listed(1, "USB-1808", "BBB222"),
    Listed(2, "USB-1608GX-2AO", "CCC333"),
]


@pytest.mark.parametrize(
    ("url", "index"),
    [
        ("uldaq://BBB222", 1),
        ("uldaq://?serial=CCC333", 2),
        ("uldaq://CCC333?serial=CCC333", 2),
        ("uldaq://USB-1808", 1),
        ("uldaq://usb-1808", 1),
        ("uldaq://?product=usb-1808", 1),
        ("uldaq://?index=0", 0),
        ("uldaq://?product=USB-1608GX-2AO&index=2", 2),
        ("uldaq://USB-1608GX-2AO?index=0", 0),
    ],
)
def test_every_criterion_given_must_hold(url: str, index: int) -> None:
    assert select_device(parse_board_url(url), THREE) == THREE[index]


def test_a_bare_url_takes_the_only_device() -> None:
    assert select_device(parse_board_url("uldaq://"), THREE[1:2]) == THREE[1]


@pytest.mark.parametrize(
    ("url", "says"),
    [
        ("uldaq://", r"^uldaq://: 3 MCC devices match; name one: USB-1608GX-2AO serial AAA111 "
         r"\(uldaq://AAA111\); USB-1808 serial BBB222 \(uldaq://BBB222\); "),
        ("uldaq://?product=USB-1608GX-2AO", r"2 MCC devices match; .*AAA111.*CCC333"),
        ("uldaq://DDD444", r"^uldaq://DDD444: no MCC device matches; found: .*AAA111.*CCC333"),
        ("uldaq://?product=USB-1808&index=0", r"no MCC device matches"),
        ("uldaq://?index=3", r"no MCC device matches"),
    ],
)  # fmt: skip
def test_no_match_or_several_is_refused_listing_the_devices(url: str, says: str) -> None:
    with pytest.raises(BoardOpenError) as refused:
        select_device(parse_board_url(url), THREE)
    assert re.search(says, str(refused.value)), str(refused.value)
    assert refused.value.exit_code == 2


@pytest.mark.parametrize("index", ["x", "-1", "1.5", "9" * 5000])
def test_an_index_that_is_no_device_number_is_one_short_line(index: str) -> None:
    with pytest.raises(BoardUrlError, match=r"is not a device number from 0") as refused:
        select_device(parse_board_url(f"uldaq://?index={index}"), THREE)
    assert len(str(refused.value)) < 200


def test_an_empty_inventory_says_to_plug_the_board_in() -> None:
    with pytest.raises(BoardOpenError, match=r"^uldaq://: no MCC device found; plug it in"):
        select_device(parse_board_url("uldaq://"), [])


def test_a_device_without_permission_is_opened_by_index_and_named_in_the_hint() -> None:
    hidden = [Listed(0, "USB-1808", "NO PERMISSION")]
    assert hidden[0].url == "uldaq://?index=0"
    with pytest.raises(BoardOpenError, match=r"without permission: install the udev rule"):
        select_device(parse_board_url("uldaq://01ABCDEF"), hidden)


@pytest.mark.parametrize(
    ("url", "says"),
    [
        ("uldaq://?index=one", r"index='one' is not a device number from 0"),
        ("uldaq://?index=-1", r"index='-1' is not a device number"),
        ("uldaq://AAA111?serial=BBB222", r"the path 'AAA111' and serial='BBB222' disagree"),
    ],
)
def test_a_malformed_url_is_a_url_error(url: str, says: str) -> None:
    with pytest.raises(BoardUrlError, match=says):
        select_device(parse_board_url(url), THREE)


def test_unknown_options_are_refused_with_the_form() -> None:
    with pytest.raises(BoardUrlError) as refused:
        parse_board_url("uldaq://?serial=A&device=1")
    assert str(refused.value) == (
        "board URL 'uldaq://?serial=A&device=1': unknown option 'device'; expected "
        "uldaq://[SERIAL or PRODUCT][?serial=SERIAL&product=PRODUCT&index=N]"
    )
