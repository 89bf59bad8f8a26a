"""The `serial://` backend: a microcontroller DAQ speaking hal/serial-bridge/PROTOCOL.md.

One package per URL scheme, so the registry imports it only when a `serial://` URL is
used; pyserial itself is imported only when a port is opened (`board.open_port`) or the
ports are listed (`discover`). The layers, bottom up: `protocol` is the codec with no
I/O (framing, messages, the host and device sessions), `link` moves its frames over a
port with timeouts, `options` and `fit` read the URL and check the bridge against the
rig, `board` is the `Board` the control loop drives, `discover` lists the ports a
bridge can be on, and `emulator` is the device side on a pty, for tests and for
rehearsing without hardware.
"""

from prctl.boards.serial.board import CAPABILITIES, SerialBridgeBoard, open_board
from prctl.boards.serial.discover import discover
from prctl.boards.serial.options import FORM, OPTIONS, check_url

__all__ = [
    "CAPABILITIES",
    "FORM",
    "OPTIONS",
    "SerialBridgeBoard",
    "check_url",
    "discover",
    "open_board",
]
