"""A serial port that plays a scripted conversation, in PyMeasure's `expected_protocol` style.

Each step is the exact bytes the host must write next and the bytes the device then
makes readable. A write that differs from the script, or any write after it ends, fails
the test at once; `assert_done` fails on expected writes never made and on reply bytes
never read. Time is virtual: a read that finds nothing waits out the port's timeout on
the shared `VirtualTime`, which the link under test reads as its clock.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterable


class VirtualTime:
    def __init__(self) -> None:
        self.t = 0.0

    def now(self) -> float:
        return self.t


def hexs(data: bytes | bytearray) -> str:
    return data.hex(" ").upper() or "(nothing)"


class ScriptedPort:
    """Implements `prctl.boards.serial.link.Port`."""

    def __init__(self, script: Iterable[tuple[bytes, bytes]], time: VirtualTime) -> None:
        self.timeout: float | None = None
        self._script = deque(script)
        self._time = time
        self._rx = bytearray()
        #: how many received bytes the host dropped with `reset_input_buffer`
        self.dropped = 0
        self.resets = 0
        self.closed = False

    @property
    def in_waiting(self) -> int:
        return len(self._rx)

    def write(self, data: bytes, /) -> int:
        assert not self.closed, f"write {hexs(data)} on a closed port"
        assert self._script, f"unexpected write {hexs(data)}: the script has ended"
        expected, reply = self._script.popleft()
        assert hexs(data) == hexs(expected), "the host wrote something else"
        self._rx += reply
        return len(data)

    def read(self, size: int = 1) -> bytes:
        assert not self.closed, "read on a closed port"
        if not self._rx:
            assert self.timeout is not None and self.timeout > 0, "a read that would block"
            self._time.t += self.timeout
            return b""
        data = bytes(self._rx[:size])
        del self._rx[:size]
        return data

    def reset_input_buffer(self) -> None:
        self.resets += 1
        self.dropped += len(self._rx)
        self._rx.clear()

    def close(self) -> None:
        self.closed = True

    def assert_done(self) -> None:
        left = [hexs(expected) for expected, _ in self._script]
        assert not left, f"expected writes never made: {left}"
        assert not self._rx, f"reply bytes never read: {hexs(self._rx)}"
