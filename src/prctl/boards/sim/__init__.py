"""The `sim://` backend: the rig's plant physics behind the `Board` interface.

One package per URL scheme, as pyserial has one handler module per scheme: the
registry imports this package only when a `sim://` URL is opened, and finds here the
three names every backend exposes (`FORM`, `OPTIONS`, `open_board`). The URL's query
options (`options`) are apart from the board (`board`) because the serial emulator
and the service parse them without opening anything.
"""

from prctl.boards.sim.board import FORM, OPTIONS, SimBoard, open_board

__all__ = ["FORM", "OPTIONS", "SimBoard", "open_board"]
