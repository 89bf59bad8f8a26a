"""`with` for a resource that has `close`: one definition for the boards and the clients.

A board must be closed (its outputs zeroed) however the block ends, and a client's
socket likewise; `contextlib.closing` would do it at every call site, this does it once
for the class.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Self


class Closing(ABC):
    """A context manager that returns itself and calls `close` at the end of the block."""

    @abstractmethod
    def close(self) -> None:
        """Release what the object holds; called once the `with` block ends."""

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc_info: object) -> None:
        # the exception, if any, is not looked at: it propagates once the block is closed
        self.close()
