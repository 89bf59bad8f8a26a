"""What crosses the socket pair between the service's two processes, as types.

The API process sends calls (`MoveCall`, `ZeroCall`, `AbortCall`), each with an `id`;
the loop process answers each id once (`Replied` with the job's typed reply, or
`Refused`), and says `Ready` once the board is open, the listening socket travelling
with it. Each message is encoded and decoded by its own class here and nowhere else
(`fields`, `from_fields`), so a new field (a move's pacing) is added in that class alone;
`prctl.service.channel` moves the bytes and refuses anything but these types. The wire
is JSON, as cheap for the loop process to read as the dicts it replaced, and private to
the two processes of one `prctl serve`: clients see only `prctl.service.protocol`.

The busy refusal is worded here too (`busy_refusal`): the API process refuses from the
snapshot what the controller would (then nothing crosses), and the controller refuses
the rare job that a stale snapshot let through (then it crosses as a `Refused`).
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass
from typing import Any, ClassVar, Self, TypeVar

from prctl.errors import ApiErrorCode
from prctl.records.schema import Mode, Pacing
from prctl.runner import Target
from prctl.service.protocol import RequestError
from prctl.service.replies import Aborting, Started, State, Zeroed

#: the key naming a message's type in its JSON
KIND = "kind"

# -- the API process to the loop process --------------------------------------------


@dataclass(frozen=True)
class MoveCall:
    """Start a move: its values as the API read and checked them (SI), and its label
    for `status` and systemd's `STATUS=`."""

    KIND: ClassVar[str] = "move"
    id: int
    target: Target
    mode: Mode
    #: None for the rig's own move time
    move_time_s: float | None
    label: str
    pacing: Pacing = "auto"

    def fields(self) -> dict[str, Any]:
        return {
            "id": self.id,
            "target": dataclasses.asdict(self.target),
            "mode": self.mode,
            "move_time_s": self.move_time_s,
            "label": self.label,
            "pacing": self.pacing,
        }

    @classmethod
    def from_fields(cls, fields: dict[str, Any]) -> MoveCall:
        return cls(
            fields["id"],
            Target(**fields["target"]),
            fields["mode"],
            fields["move_time_s"],
            fields["label"],
            fields["pacing"],
        )


@dataclass(frozen=True)
class _Bare:
    """A call that is its `id` alone."""

    id: int

    def fields(self) -> dict[str, Any]:
        return {"id": self.id}

    @classmethod
    def from_fields(cls, fields: dict[str, Any]) -> Self:
        return cls(fields["id"])


class ZeroCall(_Bare):
    """Drive the outputs to 0 V."""

    KIND: ClassVar[str] = "zero"


class AbortCall(_Bare):
    """Abort the running move (the loop process words the reason)."""

    KIND: ClassVar[str] = "abort"


# -- the loop process to the API process --------------------------------------------

#: what a call is answered with: a move `Started`, the outputs `Zeroed`, a move `Aborting`
JobReply = Started | Zeroed | Aborting
_REPLIES: dict[str, type[JobReply]] = {"started": Started, "zeroed": Zeroed, "aborting": Aborting}
_REPLY_KINDS = {reply_type: kind for kind, reply_type in _REPLIES.items()}


@dataclass(frozen=True)
class Ready:
    """The board is open: serve the listening socket sent with this message."""

    KIND: ClassVar[str] = "ready"

    def fields(self) -> dict[str, Any]:
        return {}

    @classmethod
    def from_fields(cls, fields: dict[str, Any]) -> Ready:
        del fields
        return cls()


@dataclass(frozen=True)
class Replied:
    """The call `id` was done (a move: started)."""

    KIND: ClassVar[str] = "replied"
    id: int
    reply: JobReply

    def fields(self) -> dict[str, Any]:
        kind = _REPLY_KINDS[type(self.reply)]
        return {"id": self.id, "reply": kind, "fields": dataclasses.asdict(self.reply)}

    @classmethod
    def from_fields(cls, fields: dict[str, Any]) -> Replied:
        return cls(fields["id"], _REPLIES[fields["reply"]](**fields["fields"]))


@dataclass(frozen=True)
class Refused:
    """The call `id` was refused, as the API tells its client."""

    KIND: ClassVar[str] = "refused"
    id: int
    code: ApiErrorCode
    message: str

    @classmethod
    def of(cls, ident: int, error: RequestError) -> Refused:
        return cls(ident, error.code, error.message)

    def error(self) -> RequestError:
        return RequestError(self.code, self.message)

    def fields(self) -> dict[str, Any]:
        return {"id": self.id, "code": self.code.value, "message": self.message}

    @classmethod
    def from_fields(cls, fields: dict[str, Any]) -> Refused:
        return cls(fields["id"], ApiErrorCode(fields["code"]), fields["message"])


ToLoop = MoveCall | ZeroCall | AbortCall
FromLoop = Ready | Replied | Refused
Message = ToLoop | FromLoop
M = TypeVar("M", ToLoop, FromLoop)

_TO_LOOP: dict[str, type[ToLoop]] = {t.KIND: t for t in (MoveCall, ZeroCall, AbortCall)}
_FROM_LOOP: dict[str, type[FromLoop]] = {t.KIND: t for t in (Ready, Replied, Refused)}
#: every message type, for the channel's check and the tests
MESSAGE_TYPES: tuple[type[Message], ...] = (*_TO_LOOP.values(), *_FROM_LOOP.values())


def encode(message: Message) -> bytes:
    """One message as a datagram; `TypeError` for anything that is not a message."""
    if type(message) not in MESSAGE_TYPES:
        raise TypeError(f"only the service's messages cross its channel, not {message!r}")
    return json.dumps({KIND: message.KIND, **message.fields()}, allow_nan=False).encode()


def to_loop(data: bytes) -> ToLoop:
    """A datagram as the loop process reads it: a call."""
    return _decode(data, _TO_LOOP)


def from_loop(data: bytes) -> FromLoop:
    """A datagram as the API process reads it: `Ready`, or a call's answer."""
    return _decode(data, _FROM_LOOP)


def _decode(data: bytes, types: dict[str, type[M]]) -> M:
    fields: dict[str, Any] = json.loads(data)
    kind = fields.pop(KIND)
    if kind not in types:
        raise ValueError(f"a {kind!r} message does not go this way")
    return types[kind].from_fields(fields)


def busy_refusal(stopping: bool, state: State, run_dir: str | None) -> RequestError | None:
    """Why a move or a zero cannot start now, or None when it can: `run_dir` is the
    running move's (None while it measures its start pose)."""
    if stopping:
        return RequestError(ApiErrorCode.BUSY, "the service is stopping")
    if state == "idle":
        return None
    what = "the outputs are being zeroed"
    if state == "moving":
        what = f"a move is running ({run_dir or 'measuring the start pose'})"
    return RequestError(ApiErrorCode.BUSY, f"{what}; wait for it to end, or abort it")
