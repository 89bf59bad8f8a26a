"""Which MCC device a `uldaq://` URL names, decided on the inventory alone (no driver).

The URL path holds a serial number or a product name (`uldaq://01ABCDEF`,
`uldaq://USB-1608GX-2AO`); the query may add `serial=`, `product=` and `index=` (the
0-based position in the inventory, as `prctl boards` lists it). Every criterion given
must hold; with none, the inventory must hold exactly one device.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

from prctl.boards.hints import UDEV_HINT
from prctl.boards.registry import BoardUrl
from prctl.errors import BoardOpenError, BoardUrlError
from prctl.text import shown

if TYPE_CHECKING:
    from prctl.config import RigConfig

#: What libuldaq reports as the serial of a device it may not open (no udev rule).
NO_PERMISSION_SERIAL = "NO PERMISSION"
#: far more devices than a USB bus holds
MAX_INDEX_DIGITS = 4


@dataclass(frozen=True)
class Listed:
    """One device of the inventory."""

    index: int
    product: str
    serial: str

    @property
    def url(self) -> str:
        """The URL that opens this device and no other."""
        if self.serial and self.serial != NO_PERMISSION_SERIAL:
            return f"uldaq://{self.serial}"
        return f"uldaq://?index={self.index}"

    def describe(self) -> str:
        return f"{self.product} serial {self.serial or '?'} ({self.url})"


def _index(url: BoardUrl) -> int | None:
    text = url.options.get("index")
    if text is None:
        return None
    # the length first: int() of thousands of digits is refused by Python itself
    if not (text.isdigit() and len(text) <= MAX_INDEX_DIGITS):
        raise BoardUrlError(
            f"board URL {shown(url.text)}: index={shown(text)} is not a device number from 0 "
            "(see `prctl boards`)"
        )
    return int(text)


def _serial(url: BoardUrl) -> str | None:
    path = url.path.strip("/") or None
    option = url.options.get("serial")
    if path and option and path != option:
        raise BoardUrlError(
            f"board URL {url.text!r}: the path {path!r} and serial={option!r} disagree; "
            "give one of them"
        )
    return path or option


def check_url(url: BoardUrl, rig: RigConfig) -> None:
    """Refuse a malformed `uldaq://` URL before the driver is loaded or a device listed
    (the device is checked against the rig once it is found: `fit`)."""
    del rig
    _serial(url)
    _index(url)


def select_device(url: BoardUrl, devices: Sequence[Listed]) -> Listed:
    """The one device `url` names, or `BoardOpenError` saying why not and what is there."""
    name = _serial(url)
    product = url.options.get("product")
    index = _index(url)

    def matches(device: Listed) -> bool:
        return (
            (name is None or name == device.serial or name.lower() == device.product.lower())
            and (product is None or product.lower() == device.product.lower())
            and (index is None or index == device.index)
        )

    if not devices:
        raise BoardOpenError(
            f"{url.text}: no MCC device found; plug it in and check `lsusb -d 09db:`"
        )
    chosen = [d for d in devices if matches(d)]
    found = "; ".join(d.describe() for d in devices)
    if not chosen:
        hint = ""
        if any(d.serial == NO_PERMISSION_SERIAL for d in devices):
            hint = f"; a device cannot be identified without permission: {UDEV_HINT}"
        raise BoardOpenError(f"{url.text}: no MCC device matches; found: {found}{hint}")
    if len(chosen) > 1:
        raise BoardOpenError(
            f"{url.text}: {len(chosen)} MCC devices match; name one: "
            + "; ".join(d.describe() for d in chosen)
        )
    return chosen[0]
