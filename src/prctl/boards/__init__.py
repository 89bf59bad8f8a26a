"""Board backends behind one interface, chosen by URL scheme (see `open_board`)."""

from prctl.boards.base import Board, BoardInfo, Inputs
from prctl.boards.registry import open_board, parse_board_url

__all__ = ["Board", "BoardInfo", "Inputs", "open_board", "parse_board_url"]
