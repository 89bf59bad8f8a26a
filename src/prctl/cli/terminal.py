"""The operator's terminal during a move: keys typed meanwhile neither show nor linger.

With echo on, a key pressed during the move would be drawn into the live view (and
Ctrl-C as `^C`, leaving a broken copy of the view behind); after the move, the keys
would reach the shell. So echo is off for the move's duration, and the attributes are
restored, with the typed-ahead input discarded, on every way out of the block.
"""

from __future__ import annotations

import contextlib
import termios
from collections.abc import Iterator
from typing import IO


@contextlib.contextmanager
def no_echo(stream: IO[str]) -> Iterator[None]:
    """Echo off on `stream` (a terminal; anything else is left alone) inside the block."""
    if not stream.isatty():
        yield
        return
    fd = stream.fileno()
    saved = termios.tcgetattr(fd)
    quiet = termios.tcgetattr(fd)
    quiet[3] &= ~(termios.ECHO | termios.ECHONL)
    termios.tcsetattr(fd, termios.TCSANOW, quiet)
    try:
        yield
    finally:
        # TCSAFLUSH drops what was typed meanwhile, so it never reaches the shell
        termios.tcsetattr(fd, termios.TCSAFLUSH, saved)
