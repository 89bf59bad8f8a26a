"""The serial ports `prctl boards` lists as places a bridge can be; none is opened."""

from __future__ import annotations

from collections.abc import Iterable
from typing import TYPE_CHECKING, Protocol

from prctl.boards.backend import FoundBoard

if TYPE_CHECKING:
    from prctl.config import RigConfig


class _Port(Protocol):
    """What pyserial's `ListPortInfo` tells of a port."""

    device: str
    description: str
    hwid: str
    vid: int | None


#: what is listed when no port can be a bridge
NO_BRIDGE = (
    "no USB serial port: a bridge (USB ACM or a USB-serial adapter) shows up as "
    "/dev/ttyACM* or /dev/ttyUSB* once plugged in"
)


def bridge_ports(ports: Iterable[_Port]) -> list[FoundBoard]:
    """The ports a serial bridge can be on: USB ones (a vendor id), never a PC's own UART
    (`/dev/ttyS0`, which pyserial lists with nothing known: `n/a [n/a]`)."""
    usb = sorted((p for p in ports if p.vid is not None), key=lambda p: str(p.device))
    found = [
        FoundBoard("serial", f"serial://{p.device}", f"{p.description} [{p.hwid}]") for p in usb
    ]
    return found or [FoundBoard("serial", None, NO_BRIDGE)]


def discover(rig: RigConfig) -> list[FoundBoard]:
    """The USB serial ports; a bridge is checked against the rig only once it is opened."""
    del rig
    from serial.tools.list_ports import comports

    return bridge_ports(comports())
