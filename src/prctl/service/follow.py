"""A client following a move the service runs, by polling `status` until it ends."""

from __future__ import annotations

import contextlib
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, Protocol

from prctl.errors import ServiceError, ServiceRefusedError, ServiceUnavailableError
from prctl.records.listing import outcome_from_record
from prctl.runner.abort import AbortRequest
from prctl.runner.progress import Progress, progress_from_fields

POLL_S = 0.25


class Caller(Protocol):
    """What following needs of a client (`prctl.service.client.ServiceClient`)."""

    def call(self, op: str, **fields: Any) -> dict[str, Any]: ...


def follow_move(
    client: Caller,
    run_dir: str,
    on_progress: Callable[[Progress], None],
    abort: AbortRequest | None = None,
    poll_s: float = POLL_S,
) -> dict[str, Any]:
    """The move's outcome (`prctl.records.listing.outcome`) once it has ended.

    When `abort` is set (by a signal handler) the service is asked, once, to abort the
    move; following goes on until the move has zeroed its outputs and saved its record.
    If the service goes away meanwhile, the outcome is read from the record on disk.
    """
    asked = False
    try:
        while True:
            if abort is not None and abort.is_set() and not asked:
                asked = True
                # `idle`: the move ended on its own meanwhile
                with contextlib.suppress(ServiceRefusedError):
                    client.call("abort")
            status = client.call("status")
            move = status.get("move")
            if move is None or move.get("run_dir") != run_dir:
                break
            if move.get("progress") is not None:
                on_progress(progress_from_fields(move["progress"]))
            if abort is None or asked:
                time.sleep(poll_s)
            else:
                abort.wait(poll_s)
    except ServiceUnavailableError:
        found = outcome_from_record(Path(run_dir))
        if found is None:
            raise
        return found
    last = status.get("last")
    if last is not None and last.get("dir") == run_dir:
        return dict(last)
    found = outcome_from_record(Path(run_dir))
    if found is None:
        raise ServiceError(f"the move ended, but its outcome is unknown; see {run_dir}")
    return found
