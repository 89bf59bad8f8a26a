"""The `serial://` board URL: the device path and the link's options, checked before opening.

The reply timeout bounds each round trip of the per-tick exchanges; the backend makes
two per tick (see `prctl.boards.serial.board`), and after a reply later than that it
sends the exchange again, for up to the rig's `control.max_gap` less a period. Without
`timeout=` it is set at open from the link's measured round trip
(`board.measured_timeout`), within what the period allows. A given timeout over half
the period trades retries for overruns: a slow reply makes the tick late instead of
being asked for again (for a slow link). The watchdog is the device's own: how long it
keeps the outputs driven after the host goes quiet.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from prctl.boards.registry import BoardUrl
from prctl.boards.serial.protocol import MAX_WATCHDOG_MS
from prctl.boards.url_options import option_error, quantity, require_values
from prctl.config import RigConfig
from prctl.errors import BoardUrlError
from prctl.text import shown

FORM = (
    "serial:///dev/ttyACM0[?baud=INT][&timeout=TIME][&watchdog=TIME] (a bare time is in "
    "seconds, or give a unit: timeout=3ms; defaults baud=1000000, timeout measured at open, "
    "watchdog=50ms)"
)
OPTIONS = frozenset({"baud", "timeout", "watchdog"})

DEFAULT_BAUD = 1_000_000
MAX_BAUD_DIGITS = 8
DEFAULT_WATCHDOG = "50ms"
MAX_TIMEOUT_S = 1.0
#: A tick may start up to a period late, so two periods can pass between requests.
WATCHDOG_MIN_PERIODS = 3


@dataclass(frozen=True)
class SerialOptions:
    device: str
    baud: int
    #: the longest wait for one reply to EXCHANGE, ZERO or SET_WATCHDOG (s); None: measure
    #: the link's round trip at open and set it from that
    timeout_s: float | None
    watchdog_ms: int


def parse_serial_options(url: BoardUrl, rig: RigConfig) -> SerialOptions:
    """The options of a `serial://` URL; anything wrong is one `BoardUrlError` line."""
    if not url.path:
        raise _error(url, "no device path")
    _require_device_path(url)
    require_values(url, FORM)
    opts = url.options
    period = rig.control.period
    baud_text = opts.get("baud", str(DEFAULT_BAUD))
    # the length first: int() of thousands of digits is slow, then refused by Python
    if not (baud_text.isdigit() and len(baud_text) <= MAX_BAUD_DIGITS and int(baud_text) > 0):
        raise _error(url, f"baud must be a whole number of bits per second, got {baud_text!r}")
    timeout = None if "timeout" not in opts else _seconds(url, "timeout", opts["timeout"])
    if timeout is not None and not 0 < timeout <= MAX_TIMEOUT_S:
        raise _error(url, f"timeout {timeout * 1e3:g} ms must be more than 0 and at most 1 s")
    watchdog = _seconds(url, "watchdog", opts.get("watchdog", DEFAULT_WATCHDOG))
    watchdog_ms = round(watchdog * 1e3)
    low_ms = math.ceil(WATCHDOG_MIN_PERIODS * period * 1e3)
    if abs(watchdog * 1e3 - watchdog_ms) > 1e-6 or not low_ms <= watchdog_ms <= MAX_WATCHDOG_MS:
        raise _error(
            url,
            f"watchdog {watchdog * 1e3:g} ms must be whole milliseconds from {low_ms} "
            f"({WATCHDOG_MIN_PERIODS} control periods, so it never trips between ticks) to "
            f"{MAX_WATCHDOG_MS}",
        )
    return SerialOptions(
        device=url.path, baud=int(baud_text), timeout_s=timeout, watchdog_ms=watchdog_ms
    )


def check_url(url: BoardUrl, rig: RigConfig) -> None:
    """Refuse a bad `serial://` URL without opening the port (the registry's `check_url`)."""
    parse_serial_options(url, rig)


def _require_device_path(url: BoardUrl) -> None:
    """Refuse a device that is not an absolute path before anything opens it.

    pyserial's `serial_for_url` hands `socket://`, `rfc2217://`, `loop://`, ... to its URL
    handlers, which open network connections or fake ports: a board is a local device.
    """
    if not url.path.startswith("/") or "://" in url.path:
        raise _error(url, f"the device must be an absolute device path, got {shown(url.path)}")


def _seconds(url: BoardUrl, key: str, text: str) -> float:
    return quantity(url, key, text, bare_unit="s", si_unit="s", form=FORM)


def _error(url: BoardUrl, message: str) -> BoardUrlError:
    return option_error(url, message, FORM)
