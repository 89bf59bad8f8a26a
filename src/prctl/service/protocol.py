"""The service's API: newline-delimited JSON over a Unix stream socket.

One request a line, at most `MAX_REQUEST` bytes and `MAX_DEPTH` levels of nesting (a
request is flat; the JSON parser recurses per level, so a deep one is refused by a
scan before it is parsed), each key once (`{"op":"status","op":"abort"}` is neither),
validated with pydantic; one reply a line. Every reply
has `ok`; a refused request has `error` (a short code a program can act on:
`prctl.errors.ApiErrorCode`, next to the exit codes) and `message` (one line for a
person).

The socket of rig RIG is `/run/prctl/RIG.sock` (`prctl@RIG.socket`; `client.rig_socket`).
"""

from __future__ import annotations

import json
import re
from typing import Annotated, Any, Literal

from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    PlainValidator,
    TypeAdapter,
    ValidationError,
)
from pydantic_core import PydanticCustomError

from prctl import unique_json
from prctl.errors import ApiErrorCode, DuplicateKeyError
from prctl.records.schema import Mode, Pacing
from prctl.units import MAX_LENGTH

MAX_REQUEST = 64 * 1024
MAX_DEPTH = 8
_STRING = re.compile(rb'"(?:[^"\\]|\\.)*"')
_BRACKET = re.compile(rb"[\[\]{}]")


class _Request(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


def _quantity(value: object) -> str | float:
    """Type and length only, before the handler reads any unit; `true` is not a number."""
    if isinstance(value, bool) or not isinstance(value, str | int | float):
        raise PydanticCustomError(
            "quantity", 'give a string with its unit ("3.5 mm") or a number in the default unit'
        )
    if isinstance(value, str) and not 1 <= len(value) <= MAX_LENGTH:
        raise PydanticCustomError("quantity", f"a quantity is 1 to {MAX_LENGTH} characters")
    return value


#: a quantity as on the command line, a string with its unit (`"3.5 mm"`), or a JSON
#: number in the field's default unit (inches for a length, seconds for a time)
Quantity = Annotated[str | float, PlainValidator(_quantity)]


def quantity_text(value: str | float) -> str:
    """A request's quantity as the command line's grammar reads it (a number is bare)."""
    return value if isinstance(value, str) else repr(value)


class MoveRequest(_Request):
    op: Literal["move"]
    x: Quantity
    y: Quantity
    mode: Mode = "feedforward"
    move_time: Quantity | None = None
    #: who keeps the time (`prctl run --pacing`); a pacing that cannot be had is refused
    pacing: Pacing = "auto"


class StatusRequest(_Request):
    op: Literal["status"]


class AbortRequest(_Request):
    op: Literal["abort"]


class ZeroRequest(_Request):
    op: Literal["zero"]


class RunsRequest(_Request):
    op: Literal["runs"]
    limit: int = Field(default=10, ge=1, le=1000)


Request = Annotated[
    MoveRequest | StatusRequest | AbortRequest | ZeroRequest | RunsRequest,
    Field(discriminator="op"),
]
_REQUEST: TypeAdapter[Request] = TypeAdapter(Request)


class RequestError(Exception):
    """A request that cannot be served; carries the reply's error code."""

    def __init__(self, code: ApiErrorCode, message: str) -> None:
        self.code = code
        self.message = message
        super().__init__(message)


def parse_request(line: bytes) -> Request:
    """One request line (without its newline) to a request, or `RequestError`."""
    if len(line) > MAX_REQUEST:
        raise RequestError(ApiErrorCode.TOO_LARGE, f"request over {MAX_REQUEST} bytes")
    if too_deep(line):
        raise RequestError(ApiErrorCode.BAD_REQUEST, f"nested deeper than {MAX_DEPTH} levels")
    try:
        data = unique_json.loads(line)
    except DuplicateKeyError as exc:
        raise RequestError(ApiErrorCode.BAD_REQUEST, f"{exc}; give each key once") from None
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise RequestError(ApiErrorCode.BAD_REQUEST, f"not JSON: {exc}") from None
    try:
        return _REQUEST.validate_python(data)
    except ValidationError as exc:
        err = exc.errors()[0]
        where = ".".join(str(p) for p in err["loc"]) or "request"
        raise RequestError(ApiErrorCode.BAD_REQUEST, f"{where}: {err['msg']}") from None


def too_deep(line: bytes) -> bool:
    """Whether the brackets outside strings nest deeper than `MAX_DEPTH`."""
    depth = 0
    for bracket in _BRACKET.finditer(_STRING.sub(b"", line)):
        if bracket.group() in (b"[", b"{"):
            depth += 1
            if depth > MAX_DEPTH:
                return True
        else:
            depth -= 1
    return False


def ok(**fields: Any) -> bytes:
    return encode({"ok": True, **fields})


def refused(code: ApiErrorCode, message: str) -> bytes:
    return encode({"ok": False, "error": code, "message": message})


def encode(reply: dict[str, Any]) -> bytes:
    return json.dumps(reply, separators=(",", ":"), allow_nan=False).encode() + b"\n"
