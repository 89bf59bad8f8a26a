"""The `sim://` backend: the rig's plant physics behind the `Board` interface.

One package per URL scheme, as pyserial has one handler module per scheme: the
registry imports this package only when a `sim://` URL is used, and finds here the
names every backend exposes (`prctl.boards.registry`). The URL's query options
(`options`) are apart from the board (`board`) because the serial emulator parses
them without opening anything; the faults a URL can ask for are one table (`faults`).
"""

from prctl.boards.sim.board import CAPABILITIES, SimBoard, discover, open_board
from prctl.boards.sim.options import FORM, OPTIONS, check_url

__all__ = ["CAPABILITIES", "FORM", "OPTIONS", "SimBoard", "check_url", "discover", "open_board"]
