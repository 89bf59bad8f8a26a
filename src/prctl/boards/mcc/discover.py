"""The MCC devices `prctl boards` lists, each checked against the rig.

Nothing is connected or written: a device is described from its info, which needs no
connection, and so is whether it can play a table on its own clock (its pacers at the
rig's period). When none can be listed (no libuldaq, say), one entry without a URL says
why and how to fix it.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from prctl.boards.backend import FoundBoard
from prctl.boards.hints import UDEV_HINT
from prctl.boards.mcc.driver import (
    capabilities,
    import_uldaq,
    inventory,
    listed,
    pacer_caps,
    release,
)
from prctl.boards.mcc.fit import DeviceCaps, fit_problems
from prctl.boards.mcc.pacing import pacing_refusal
from prctl.boards.mcc.playback import ScanChannels
from prctl.boards.mcc.selection import NO_PERMISSION_SERIAL, Listed
from prctl.errors import BoardError, DriverMissingError

if TYPE_CHECKING:
    from prctl.config import RigConfig


def _describe(caps: DeviceCaps) -> str:
    se, diff = caps.ai_channels.get("single-ended", 0), caps.ai_channels.get("differential", 0)
    return (
        f"{caps.product} serial {caps.serial}: {se} A/D ({diff} differential) "
        f"{caps.ai_bits}-bit; {caps.ao_channels} D/A {','.join(caps.ao_ranges) or '-'} "
        f"{caps.ao_bits}-bit"
    )


def _entry(ul: Any, descriptor: Any, device_listed: Listed, rig: RigConfig) -> FoundBoard:
    device = ul.DaqDevice(descriptor)
    try:
        caps = capabilities(ul, device, device_listed)
        pacers = pacer_caps(device, caps.product)
    finally:
        release(device)
    if device_listed.serial == NO_PERMISSION_SERIAL:
        problem: str | None = f"no permission to open it: {UDEV_HINT}"
    else:
        misfits = fit_problems(caps, rig)
        problem = f"cannot run rig {rig.name}: " + "; ".join(misfits) if misfits else None
    ao, ai = ScanChannels.of(rig.daq.channels.ao), ScanChannels.of(rig.daq.channels.ai)
    cannot_pace = pacing_refusal(pacers, rig.control.period, ao.width, ai.width)
    return FoundBoard("uldaq", device_listed.url, _describe(caps), problem, cannot_pace)


def discover(rig: RigConfig) -> list[FoundBoard]:
    """Each MCC USB device, checked against `rig`; or one entry saying why there are none."""
    try:
        ul = import_uldaq()
        descriptors = inventory(ul, "listing the MCC devices")
    except (DriverMissingError, BoardError) as exc:
        return [FoundBoard("uldaq", None, "MCC devices cannot be listed", str(exc))]
    if not descriptors:
        return [FoundBoard("uldaq", None, "no MCC device plugged in (check `lsusb -d 09db:`)")]
    return [
        _entry(ul, descriptor, device_listed, rig)
        for descriptor, device_listed in zip(descriptors, listed(descriptors), strict=True)
    ]
