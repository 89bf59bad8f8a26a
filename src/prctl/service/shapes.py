"""The clients' checks of the service's replies: every field a client reads, typed first.

A client must not trust a reply into a traceback: one of the wrong shape (not JSON, a
key given twice, a list, a field missing or of the wrong type: a broken or other service
on the socket) is `MalformedReplyError`, one line and exit 1, naming the field. Only what a client
reads is checked, so a service may add fields. Standard library only (the progress
fields are looked up when a progress is there), so `prctl status` stays quick.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, NoReturn

from prctl import unique_json
from prctl.errors import (
    DuplicateKeyError,
    MalformedReplyError,
    ServiceRefusedError,
)
from prctl.text import printable

#: a reply line longer than this is not read on (the longest, `runs` of 1000, is ~0.5 MB)
MAX_REPLY = 4 * 1024 * 1024

#: raises `MalformedReplyError` unless the value (at the dotted place) has the shape
Check = Callable[[object, str], None]


def _malformed(where: str, what: str) -> NoReturn:
    raise MalformedReplyError(f"malformed reply from the service: {where} {what}")


def text(value: object, where: str) -> None:
    if not isinstance(value, str):
        _malformed(where, "is not a string")


def integer(value: object, where: str) -> None:
    if isinstance(value, bool) or not isinstance(value, int):
        _malformed(where, "is not an integer")


def number(value: object, where: str) -> None:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        _malformed(where, "is not a finite number")


def flag(value: object, where: str) -> None:
    if not isinstance(value, bool):
        _malformed(where, "is not true or false")


def true(value: object, where: str) -> None:
    if value is not True:
        _malformed(where, "is not true")


def nullable(check: Check) -> Check:
    def checked(value: object, where: str) -> None:
        if value is not None:
            check(value, where)

    return checked


def list_of(check: Check, at_least: int = 0) -> Check:
    def checked(value: object, where: str) -> None:
        if not isinstance(value, list):
            _malformed(where, "is not a list")
        if len(value) < at_least:
            _malformed(where, f"has fewer than {at_least} items")
        for i, item in enumerate(value):
            check(item, f"{where}[{i}]")

    return checked


def obj(required: dict[str, Check], optional: dict[str, Check] | None = None) -> Check:
    """An object with the `required` keys, and the `optional` ones checked when there."""

    def checked(value: object, where: str) -> None:
        if not isinstance(value, dict):
            _malformed(where, "is not an object")
        for key, check in required.items():
            if key not in value:
                _malformed(f"{where}.{key}", "is missing")
            check(value[key], f"{where}.{key}")
        for key, check in (optional or {}).items():
            if key in value:
                check(value[key], f"{where}.{key}")

    return checked


def _progress(value: object, where: str) -> None:
    """A progress snapshot (`runner.progress.Progress`'s fields; NaN arrives as null)."""
    from prctl.runner.progress import Progress

    by_type: dict[str, Check] = {
        "str": text,
        "int": integer,
        "float": nullable(number),
        "str | None": nullable(text),
    }
    fields = {name: by_type[str(spec.type)] for name, spec in Progress.__dataclass_fields__.items()}
    stage = fields.pop("stage")
    obj({"stage": stage}, fields)(value, where)


OUTCOME = obj(
    {"dir": text, "status": text, "exit_code": integer, "summary": list_of(text, at_least=1)},
    {"outputs_zeroed": flag, "reason": nullable(text)},
)
MOVE_STATUS = obj(
    {"run_dir": nullable(text), "label": text, "mode": text, "progress": nullable(_progress)}
)
#: `prctl status` shows the loop-back channels 0 and 2
INPUTS = obj({"ai_v": list_of(number, at_least=3), "theta_rad": number, "xoa_m": number})
STATUS = obj(
    {"state": text, "rig": text, "board": text, "rig_source": text},
    {
        "stopping": flag,
        "board_error": nullable(text),
        "inputs": nullable(INPUTS),
        "move": nullable(MOVE_STATUS),
        "last": nullable(OUTCOME),
    },
)
#: the replies the clients read, by request
REPLIES: dict[str, Check] = {
    "move": obj({"run_dir": text}),
    "status": STATUS,
    # exit 0 only on an acknowledgement of the abort, not on any `ok`
    "abort": obj({"aborting": true, "run_dir": nullable(text)}),
}
REFUSAL = obj({"error": text, "message": text})


def _printable(value: Any) -> Any:
    """Every text in a reply made printable: the clients print what the service says."""
    if isinstance(value, str):
        return printable(value)
    if isinstance(value, dict):
        return {printable(k): _printable(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_printable(v) for v in value]
    return value


def parse_reply(op: str, line: bytes) -> dict[str, Any]:
    """The reply line to request `op`, checked; a refusal raises `ServiceRefusedError`."""
    try:
        reply = _printable(unique_json.loads(line))
    except DuplicateKeyError as exc:
        _malformed(op, f"is ambiguous ({exc})")
    except (ValueError, RecursionError) as exc:
        why = "nests too deep" if isinstance(exc, RecursionError) else f"is not JSON ({exc})"
        _malformed(op, why)
    if not isinstance(reply, dict):
        _malformed(op, "is not an object")
    flag(reply.get("ok"), f"{op}.ok")
    if reply["ok"] is False:
        REFUSAL(reply, op)
        raise ServiceRefusedError(reply["error"], reply["message"])
    REPLIES.get(op, obj({}))(reply, op)
    return reply
