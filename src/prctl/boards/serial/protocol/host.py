"""The host session: numbering requests and matching their replies (no I/O).

It sits above the messages and below the `serial://` link, which owns the port and
the clock: a session only turns bytes into the typed reply of the one outstanding
request, or into the error the control loop must see (a stale sequence number, an
ERROR reply, a reply of the wrong type), so it is tested without a port or a clock.
"""

from __future__ import annotations

from typing import Any, Generic

from prctl.boards.serial.protocol.codec import R, Request, decode_reply, encode_request
from prctl.boards.serial.protocol.framing import (
    MAX_PAYLOAD,
    U8,
    Frame,
    FrameDecoder,
    check_int,
    next_seq,
)
from prctl.boards.serial.protocol.messages import ErrorReply
from prctl.errors import BoardError, BoardTimeoutError

#: how many sequence numbers behind its own a retry or recovery request drops late replies
LATE_WINDOW = 8


def _late(seq: int, own: int) -> bool:
    """`seq` answers one of the `LATE_WINDOW` requests sent just before `own`."""
    return 0 < (own - seq) % 256 <= LATE_WINDOW


class Pending(Generic[R]):
    """One request on the wire, waiting for its reply (made by ``HostSession.start``)."""

    def __init__(
        self,
        session: HostSession,
        seq: int,
        request: Request[R],
        *,
        skip_late: bool = False,
    ) -> None:
        self.session: HostSession = session
        self.seq: int = seq
        self.request: Request[R] = request
        self.skip_late = skip_late
        #: the bytes to write to the port
        self.wire: bytes = encode_request(seq, request)
        self._reply: R | None = None
        self._stats_at_start = session.decoder.stats

    def feed(self, data: bytes | bytearray | memoryview) -> R | None:
        """The reply once it is complete, else None; raises BoardError on a bad one."""
        if self._reply is not None:
            return self._reply
        self._check_live()
        return self._match(self.session._frames(self.session.decoder.feed(data)))

    def stall(self) -> R | None:
        """Bytes stopped for the inter-byte timeout: rescan what a partial frame holds."""
        if self._reply is not None:
            return self._reply
        self._check_live()
        return self._match(self.session._frames(self.session.decoder.flush()))

    def timed_out(self, waited_s: float) -> BoardTimeoutError:
        """The error to raise when the reply is late; the request is abandoned."""
        now = self.session.decoder.stats
        was = self._stats_at_start
        self.session._abandon(self)
        return BoardTimeoutError(
            f"no reply to {self.request.TYPE.name} (seq {self.seq}) within "
            f"{waited_s * 1000:.1f} ms; meanwhile {now.discarded_bytes - was.discarded_bytes} "
            f"bytes discarded, {now.bad_crc - was.bad_crc} bad CRCs"
        )

    def _check_live(self) -> None:
        if self.session.outstanding is not self:
            raise BoardError(f"{self.request.TYPE.name} (seq {self.seq}) is no longer outstanding")

    def _match(self, frames: list[Frame]) -> R | None:
        for k, frame in enumerate(frames):
            if self.skip_late and _late(frame.seq, self.seq):
                continue
            try:
                reply = self._check(frame)
            except BoardError:
                # Whatever follows a bad reply cannot be trusted to line up either.
                self.session.resync()
                raise
            self.session._finish(self, frames[k + 1 :])
            self._reply = reply
            return reply
        return None

    def _check(self, frame: Frame) -> R:
        if frame.seq != self.seq:
            raise BoardError(
                f"reply with sequence {frame.seq} to {self.request.TYPE.name} "
                f"(seq {self.seq}): a stale or unsolicited frame"
            )
        reply = decode_reply(frame)
        if isinstance(reply, ErrorReply):
            raise reply.to_error()
        return self.request.answer(reply)


class HostSession:
    """Numbers requests and matches replies; one request outstanding at a time.

    Strictly one at a time because a late reply must not be taken for another's: it
    arrives with an old sequence number and fails the next request, unless that one is
    a retry or a recovery (`skip_late`), which drops it.
    """

    def __init__(self, *, first_seq: int = 0, max_payload: int = MAX_PAYLOAD) -> None:
        check_int("first sequence number", first_seq, 0, U8)
        self.decoder = FrameDecoder(max_payload)
        self._seq = first_seq
        self._outstanding: Pending[Any] | None = None
        self._backlog: list[Frame] = []

    @property
    def outstanding(self) -> Pending[Any] | None:
        return self._outstanding

    @property
    def next_seq(self) -> int:
        return self._seq

    def start(self, request: Request[R], *, skip_late: bool = False) -> Pending[R]:
        """Number a request. `skip_late`: drop replies to the requests sent just before
        it instead of failing on them; for a retry after a late reply, or a recovery after
        a fault, when the replies given up on may still be on their way."""
        if self._outstanding is not None:
            raise BoardError(
                f"{self._outstanding.request.TYPE.name} (seq {self._outstanding.seq}) "
                "is still outstanding: wait for its reply or time it out"
            )
        seq = self._seq
        self._seq = next_seq(seq)
        pending = Pending(self, seq, request, skip_late=skip_late)
        self._outstanding = pending
        return pending

    def resync(self) -> None:
        """Drop the outstanding request and everything received but not yet matched."""
        self.decoder.reset()
        self._backlog.clear()
        self._outstanding = None

    def _frames(self, new: list[Frame]) -> list[Frame]:
        frames = self._backlog + new
        self._backlog = []
        return frames

    def _finish(self, pending: Pending[Any], rest: list[Frame]) -> None:
        if self._outstanding is pending:
            self._outstanding = None
        # Kept so the next request sees them and fails on their sequence numbers.
        self._backlog = list(rest)

    def _abandon(self, pending: Pending[Any]) -> None:
        if self._outstanding is pending:
            self._outstanding = None
