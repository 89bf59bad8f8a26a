"""A client following a move: progress passed on, abort sent once, the service's loss survived."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from prctl.errors import (
    EXIT_INTERRUPTED,
    ServiceError,
    ServiceRefusedError,
    ServiceUnavailableError,
)
from prctl.runner.abort import AbortRequest
from prctl.runner.progress import Progress
from prctl.service.client import rig_socket, unavailable
from prctl.service.follow import follow_move
from tests.unit.test_records_listing import write_run

RUN = "/runs/20260101-120000-fast"
LAST = {"dir": RUN, "status": "completed", "exit_code": 0, "summary": ["completed"]}


def moving(tick: int, run_dir: str = RUN) -> dict[str, Any]:
    progress = {"stage": "move", "tick": tick, "ticks": 10, "theta_rad": None}
    return {"state": "moving", "move": {"run_dir": run_dir, "progress": progress}}


class Scripted:
    """Answers `status` from a script; records every call; `abort` may be refused."""

    def __init__(self, *statuses: dict[str, Any] | Exception) -> None:
        self.statuses = list(statuses)
        self.calls: list[str] = []
        self.abort_reply: dict[str, Any] | Exception = {"aborting": True}

    def call(self, op: str, **_fields: Any) -> dict[str, Any]:
        self.calls.append(op)
        reply = self.statuses.pop(0) if op == "status" else self.abort_reply
        if isinstance(reply, Exception):
            raise reply
        return reply


def test_progress_is_passed_on_until_the_move_is_the_last_one() -> None:
    client = Scripted(moving(0), moving(5), {"state": "idle", "last": LAST})
    seen: list[Progress] = []
    assert follow_move(client, RUN, seen.append, poll_s=0) == LAST
    assert [p.tick for p in seen] == [0, 5]
    assert client.calls == ["status"] * 3


def test_an_interrupt_sends_one_abort_and_follows_to_the_end() -> None:
    abort = AbortRequest()
    abort.request("SIGINT received", EXIT_INTERRUPTED)
    last = LAST | {"status": "aborted", "exit_code": 1}
    client = Scripted(moving(3), moving(4), {"state": "idle", "last": last})
    assert follow_move(client, RUN, lambda _p: None, abort, poll_s=0) == last
    assert client.calls == ["abort", "status", "status", "status"]


def test_an_abort_refused_because_the_move_just_ended_is_fine() -> None:
    abort = AbortRequest()
    abort.request("SIGINT received", EXIT_INTERRUPTED)
    client = Scripted({"state": "idle", "last": LAST})
    client.abort_reply = ServiceRefusedError("idle", "no move is running; nothing to abort")
    assert follow_move(client, RUN, lambda _p: None, abort, poll_s=0) == LAST


def test_the_outcome_is_read_from_the_record_when_the_service_goes(tmp_path: Path) -> None:
    run_dir = write_run(tmp_path, "20260101-120000-fast", "fast", "aborted")
    gone = ServiceUnavailableError("lost the prctl service", socket_path="s")
    client = Scripted(moving(1, str(run_dir)), gone)
    outcome = follow_move(client, str(run_dir), lambda _p: None, poll_s=0)
    assert (outcome["status"], outcome["exit_code"]) == ("aborted", 1)
    with pytest.raises(ServiceUnavailableError):  # no record to fall back on
        follow_move(Scripted(gone), str(tmp_path / "none"), lambda _p: None, poll_s=0)


def test_a_move_that_vanished_without_outcome_is_an_error(tmp_path: Path) -> None:
    other = LAST | {"dir": "/runs/another"}
    with pytest.raises(ServiceError, match="outcome is unknown"):
        follow_move(Scripted({"state": "idle", "last": other}), str(tmp_path), lambda _p: None)


def test_the_rigs_socket_and_the_reasons_nothing_answers() -> None:
    assert rig_socket("prototype") == Path("/run/prctl/prototype.sock")
    assert rig_socket("/etc/prctl/bench-2.toml") == Path("/run/prctl/bench-2.sock")
    path = Path("/run/prctl/prototype.sock")
    refused = str(unavailable(path, ConnectionRefusedError(), rig="/etc/prctl/bench-2.toml"))
    assert refused.startswith("no prctl service for this rig: nothing listens on")
    assert "systemctl enable --now prctl@bench-2.socket`" in refused
    assert "--socket" not in refused  # it was given
    unknown = str(unavailable(path, FileNotFoundError(), socket_given=False))
    assert "prctl@RIG.socket` (RIG: the rig's name), or give --socket PATH" in unknown
    denied = unavailable(path, PermissionError())
    assert "join the prctl group" in str(denied) and denied.exit_code == 2
