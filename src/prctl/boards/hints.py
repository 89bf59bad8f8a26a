"""What to do about a board the operating system will not let us open.

The udev rule and the `prctl` group cover both the MCC USB devices and the USB-serial
bridges, so the advice is the same whichever backend (or `prctl boards`) meets the
refusal; it lives here so that no backend imports it from another.
"""

from __future__ import annotations

UDEV_HINT = (
    "install the udev rule hal/udev/60-prctl.rules (sudo cp hal/udev/60-prctl.rules "
    "/etc/udev/rules.d/ && sudo udevadm control --reload-rules && sudo udevadm trigger) "
    "and add yourself to group prctl (sudo usermod -aG prctl $USER, then log in again)"
)
