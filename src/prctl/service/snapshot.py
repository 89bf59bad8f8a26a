"""The loop's status, published to the API process through a shared-memory block.

The loop process writes the latest `status` as JSON here (at each change and with each
progress snapshot of a move); the API process reads it for every `status` request
without a word to the loop process, so no number or rate of requests costs the loop
anything. A sequence counter guards the block (a seqlock): the writer makes it odd,
writes, makes it even; a reader copies and retries when the counter moved or was odd,
so the writer never waits for a reader. A reader waits for a time, not a number of
tries: a writer preempted mid-copy on a loaded machine holds the block odd for as long as
the scheduler keeps it off a CPU, which a count of fast retries can outlast.
"""

from __future__ import annotations

import mmap
import struct
import threading
import time

#: room for the status JSON (with the last move's outcome it is about 2 KiB)
SIZE = 64 * 1024
_HEADER = struct.Struct("=QI")  # sequence, payload length
#: a reader gives up when the block has stayed torn this long (a writer holds it for
#: microseconds, or for a preemption of tens of milliseconds)
READ_TIMEOUT_S = 1.0
#: torn copies retried at once before the reader sleeps between tries, so that a reader
#: waiting out a preempted writer does not keep a CPU from it
SPIN_ATTEMPTS = 100
_NAP_S = 1e-4


class SnapshotTooLargeError(ValueError):
    """A snapshot does not fit the block."""


class Snapshot:
    """One block shared by the processes forked after it was made."""

    def __init__(self) -> None:
        # Anonymous and MAP_SHARED: a forked child sees the same pages.
        self._map = mmap.mmap(-1, SIZE, flags=mmap.MAP_SHARED)
        self._write_lock = threading.Lock()

    def publish(self, payload: bytes) -> None:
        """Replace the snapshot; thread-safe among writers, never waits for a reader."""
        if _HEADER.size + len(payload) > SIZE:
            raise SnapshotTooLargeError(f"a snapshot of {len(payload)} bytes exceeds {SIZE}")
        with self._write_lock:
            sequence, _ = _HEADER.unpack_from(self._map, 0)
            _HEADER.pack_into(self._map, 0, sequence + 1, 0)
            self._map[_HEADER.size : _HEADER.size + len(payload)] = payload
            _HEADER.pack_into(self._map, 0, sequence + 2, len(payload))

    def read(self) -> bytes:
        """The latest snapshot (empty before the first), never a torn one."""
        deadline = time.monotonic() + READ_TIMEOUT_S
        attempt = 0
        while True:
            before, length = _HEADER.unpack_from(self._map, 0)
            payload = self._map[_HEADER.size : _HEADER.size + length]
            after, _ = _HEADER.unpack_from(self._map, 0)
            if before == after and before % 2 == 0:
                return payload
            if time.monotonic() > deadline:
                raise TimeoutError(f"no consistent snapshot within {READ_TIMEOUT_S:g} s")
            attempt += 1
            time.sleep(0 if attempt < SPIN_ATTEMPTS else _NAP_S)

    def close(self) -> None:
        self._map.close()
