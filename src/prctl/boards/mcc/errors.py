"""uldaq's error codes as prctl errors, each with what to do about it (docs/design.md §10).

At open every failure is a `BoardOpenError` (exit 2, nothing moved). Mid-move a device
that stopped answering (`DEAD_DEV`, which is what a USB timeout returns, or
`TIMEDOUT`) is a `BoardTimeoutError`; anything else is a `BoardError` naming the code.
"""

from __future__ import annotations

from prctl.boards.hints import UDEV_HINT
from prctl.errors import BoardError, BoardOpenError, BoardTimeoutError

INSTALL_HINT = "install it with: sudo scripts/install-libuldaq.sh (see hal/README.md)"

TIMEOUT_CODES = frozenset({"DEAD_DEV", "TIMEDOUT"})

HINTS = {
    "USB_DEV_NO_PERMISSION": UDEV_HINT,
    "DEV_NOT_CONNECTED": "check the USB cable and the board's power, then `prctl boards`",
    "DEV_NOT_FOUND": "it was unplugged or renumbered; check the cable and run `prctl boards`",
    "DEAD_DEV": "the board stopped answering (a USB timeout); check the cable, unplug "
    "and replug the board",
    "TIMEDOUT": "the board did not answer in time; check the cable, unplug and replug it",
    "USB_INTERFACE_CLAIMED": "another program holds the board; stop it (the prctl "
    "service? systemctl stop 'prctl@*')",
}


def ul_error(name: str, code: int, message: str, doing: str, *, opening: bool) -> BoardError:
    """The prctl error for uldaq error `name` (`code`, `message`) met while `doing`."""
    hint = HINTS.get(name)
    text = f"{doing}: {message} ({name})" + (f"; {hint}" if hint else "")
    if opening:
        return BoardOpenError(text, code=code)
    if name in TIMEOUT_CODES:
        return BoardTimeoutError(text, code=code)
    return BoardError(text, code=code)
