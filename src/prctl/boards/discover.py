"""The boards `prctl boards` lists: the simulator, MCC devices and serial ports.

Nothing is connected or written: MCC devices are described from their info, which
needs no connection. When a kind of board cannot be listed (no libuldaq, say), one
entry without a URL says why and how to fix it.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol

from prctl.boards.hints import UDEV_HINT
from prctl.boards.mcc.driver import capabilities, import_uldaq, inventory, listed, release
from prctl.boards.mcc.fit import DeviceCaps, fit_problems
from prctl.boards.mcc.selection import NO_PERMISSION_SERIAL, Listed
from prctl.errors import BoardError, DriverMissingError

if TYPE_CHECKING:
    from prctl.config import RigConfig


@dataclass(frozen=True)
class Seen:
    """A board that can be opened at `url`, or (url None) why none of a kind can."""

    kind: str
    url: str | None
    description: str
    problem: str | None = None


def simulator() -> list[Seen]:
    return [Seen("sim", "sim://", "the simulated board: the rig's plant physics, no hardware")]


def _describe(caps: DeviceCaps) -> str:
    se, diff = caps.ai_channels.get("single-ended", 0), caps.ai_channels.get("differential", 0)
    return (
        f"{caps.product} serial {caps.serial}: {se} A/D ({diff} differential) "
        f"{caps.ai_bits}-bit; {caps.ao_channels} D/A {','.join(caps.ao_ranges) or '-'} "
        f"{caps.ao_bits}-bit"
    )


def _mcc_entry(ul: Any, descriptor: Any, device_listed: Listed, rig: RigConfig) -> Seen:
    device = ul.DaqDevice(descriptor)
    try:
        caps = capabilities(ul, device, device_listed)
    finally:
        release(device)
    if device_listed.serial == NO_PERMISSION_SERIAL:
        problem: str | None = f"no permission to open it: {UDEV_HINT}"
    else:
        misfits = fit_problems(caps, rig)
        problem = f"cannot run rig {rig.name}: " + "; ".join(misfits) if misfits else None
    return Seen("uldaq", device_listed.url, _describe(caps), problem)


def mcc_devices(rig: RigConfig) -> list[Seen]:
    """Each MCC USB device, checked against `rig`; or one entry saying why there are none."""
    try:
        ul = import_uldaq()
        descriptors = inventory(ul, "listing the MCC devices")
    except (DriverMissingError, BoardError) as exc:
        return [Seen("uldaq", None, "MCC devices cannot be listed", str(exc))]
    if not descriptors:
        return [Seen("uldaq", None, "no MCC device plugged in (check `lsusb -d 09db:`)")]
    return [
        _mcc_entry(ul, descriptor, device_listed, rig)
        for descriptor, device_listed in zip(descriptors, listed(descriptors), strict=True)
    ]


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


def bridge_ports(ports: Iterable[_Port]) -> list[Seen]:
    """The ports a serial bridge can be on: USB ones (a vendor id), never a PC's own UART
    (`/dev/ttyS0`, which pyserial lists with nothing known: `n/a [n/a]`)."""
    usb = sorted((p for p in ports if p.vid is not None), key=lambda p: str(p.device))
    found = [Seen("serial", f"serial://{p.device}", f"{p.description} [{p.hwid}]") for p in usb]
    return found or [Seen("serial", None, NO_BRIDGE)]


def serial_ports() -> list[Seen]:
    from serial.tools.list_ports import comports

    return bridge_ports(comports())


def discover(rig: RigConfig) -> list[Seen]:
    return [*simulator(), *mcc_devices(rig), *serial_ports()]
