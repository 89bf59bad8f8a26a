"""The `serial://` backend: a microcontroller DAQ speaking hal/serial-bridge/PROTOCOL.md.

One package per URL scheme, so the registry imports it only when a `serial://` URL is
opened; pyserial itself is imported only when a port is opened (`board.connect`). The
layers, bottom up: `protocol` is the codec with no I/O (framing, messages, the host
and device sessions), `link` moves its frames over a port with timeouts, `options`
and `fit` read the URL and check the bridge against the rig, `board` is the `Board`
the control loop drives, and `emulator` is the device side on a pty, for tests and
for rehearsing without hardware.
"""

from prctl.boards.serial.board import FORM, OPTIONS, SerialBridgeBoard, open_board

__all__ = ["FORM", "OPTIONS", "SerialBridgeBoard", "open_board"]
