"""The serial:// URL's options: defaults, units, and one clear line for each bad value."""

from __future__ import annotations

import functools
import socket

import pytest

from prctl.boards.registry import parse_board_url
from prctl.boards.serial.options import FORM, SerialOptions, parse_serial_options
from prctl.config import RigConfig, load_rig
from prctl.errors import BoardUrlError
from tests.unit.cli import one_error_line, prctl


@functools.cache
def prototype() -> RigConfig:
    return load_rig("prototype")


def options(url: str) -> SerialOptions:
    return parse_serial_options(parse_board_url(url), prototype())


def test_defaults() -> None:
    assert options("serial:///dev/ttyACM0") == SerialOptions(
        device="/dev/ttyACM0", baud=1_000_000, timeout_s=None, watchdog_ms=50
    )  # no timeout given: it is measured when the board opens


def test_values_with_and_without_units() -> None:
    got = options("serial:///dev/ttyUSB1?baud=115200&timeout=0.008&watchdog=0.2s")
    assert (got.device, got.baud, got.watchdog_ms) == ("/dev/ttyUSB1", 115200, 200)
    assert got.timeout_s == pytest.approx(0.008)
    assert options("serial:///dev/x?timeout=5ms&watchdog=1000ms").watchdog_ms == 1000


@pytest.mark.parametrize(
    ("url", "why"),
    [
        ("serial://", "no device path"),
        ("serial://socket://127.0.0.1:9", "the device must be an absolute device path"),
        ("serial://rfc2217://localhost:7000", "the device must be an absolute device path"),
        ("serial://loop://", "the device must be an absolute device path"),
        ("serial:///dev/x/socket://h:1", "the device must be an absolute device path"),
        ("serial://dev/ttyACM0", "the device must be an absolute device path"),
        ("serial:///dev/x?baud=fast", "baud must be a whole number"),
        ("serial:///dev/x?baud=0", "baud must be a whole number"),
        ("serial:///dev/x?timeout=", "option 'timeout' has no value"),
        ("serial:///dev/x?timeout=0", "timeout 0 ms must be more than 0"),
        ("serial:///dev/x?timeout=2s", "at most 1 s"),
        ("serial:///dev/x?timeout=3 m", "wrong dimension"),
        ("serial:///dev/x?watchdog=50", "watchdog 50000 ms"),  # bare: seconds
        ("serial:///dev/x?watchdog=20ms", "from 30 \\(3 control periods"),
        ("serial:///dev/x?watchdog=50.5ms", "whole milliseconds"),
    ],
)
def test_bad_values_are_one_line_with_the_form(url: str, why: str) -> None:
    with pytest.raises(BoardUrlError, match=why) as refused:
        options(url)
    message = str(refused.value)
    assert "\n" not in message
    assert message.startswith(f"board URL {url!r}") and message.endswith(FORM)


def test_an_unknown_option_is_refused_by_the_registry() -> None:
    with pytest.raises(BoardUrlError, match="unknown option 'speed'"):
        parse_board_url("serial:///dev/ttyACM0?speed=9600")


def test_a_pyserial_url_never_reaches_the_network() -> None:
    """`serial://socket://HOST:PORT` is refused before pyserial's socket handler connects."""
    with socket.create_server(("127.0.0.1", 0)) as server:
        port = server.getsockname()[1]
        url = f"serial://socket://127.0.0.1:{port}"
        result = prctl("zero", "--board", url)
        assert result.returncode == 2, result.stderr
        assert "the device must be an absolute device path" in one_error_line(result)
        server.setblocking(False)
        with pytest.raises(BlockingIOError):
            server.accept()  # nobody connected
