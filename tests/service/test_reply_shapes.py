"""The clients check every reply's shape: a malformed one is exit 1 and one line.

The parser is fuzzed (hypothesis, bounded) with arbitrary bytes, arbitrary JSON and
valid replies with one field broken: it returns a reply the client's code then reads
without an error, or raises one of the clients' errors, never anything else. The
commands are run against a fake service on a socket that answers a set line.
"""

from __future__ import annotations

import json
import socket
import threading
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from prctl.cli.status import status_lines
from prctl.errors import MalformedReplyError, ServiceRefusedError
from prctl.runner import Target
from prctl.runner.progress import Progress, progress_fields
from prctl.service.replies import Aborting, IdleInputs, MoveStatus, Started, Status
from prctl.service.shapes import parse_reply
from tests.unit.cli import one_error_line, prctl

#: multi-process: a running service's replies
pytestmark = pytest.mark.slow

OUTCOME = {
    "dir": "runs/20260101-000000-fast",
    "status": "completed",
    "reason": "",
    "exit_code": 0,
    "outputs_zeroed": True,
    "summary": ["completed", "outputs zeroed: yes"],
}
MOVING = Status(
    state="moving",
    stopping=False,
    rig="fast",
    rig_source="fast.toml",
    board="sim://",
    board_error=None,
    inputs=None,
    last=OUTCOME,
    move=MoveStatus(
        run_dir="runs/r",
        label="x=1, y=1",
        target=Target(0.01, 0.01),
        mode="feedforward",
        aborting=False,
        progress=progress_fields(Progress("move", tick=3, ticks=10, t_s=0.03)),
    ),
)
IDLE = Status(
    state="idle",
    stopping=True,
    rig="fast",
    rig_source="fast.toml",
    board="sim://",
    board_error="the A/D read failed",
    inputs=IdleInputs(age_s=0.1, ai_v=[0.1, 0.2, 0.3, 0.4], theta_rad=0.0, xoa_m=0.085),
    last=None,
)
#: replies as the service builds them (`service.replies`), by request
VALID: dict[str, list[dict[str, Any]]] = {
    "move": [Started("runs/r").to_json()],
    "status": [MOVING.to_json(), IDLE.to_json()],
    "abort": [Aborting("runs/r").to_json(), Aborting(None).to_json()],
}
JSON = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=20),
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=8), inner),
    max_leaves=20,
)
CLIENT_ERRORS = (MalformedReplyError, ServiceRefusedError)


def line(reply: object) -> bytes:
    return json.dumps({"ok": True, **reply} if isinstance(reply, dict) else reply).encode()


@pytest.mark.parametrize(("op", "reply"), [(op, r) for op, rs in VALID.items() for r in rs])
def test_the_services_own_replies_pass(op: str, reply: dict[str, Any]) -> None:
    assert parse_reply(op, line(reply)) == {"ok": True, **reply}


@pytest.mark.parametrize(
    ("op", "raw", "said"),
    [
        ("status", b"<html>", "status is not JSON"),
        ("status", b"[1, 2]", "status is not an object"),
        ("status", b"[" * 100_000, "status nests too deep"),
        ("status", b'{"ok": 1}', "status.ok is not true or false"),
        ("status", line({"state": "idle", "rig": "fast"}), "status.board is missing"),
        ("status", line(MOVING.to_json() | {"last": []}), "status.last is not an object"),
        ("move", line({"run_dir": 7}), "move.run_dir is not a string"),
        ("abort", line({}), "abort.aborting is missing"),
        ("abort", line({"aborting": "yes", "run_dir": None}), "abort.aborting is not true"),
        ("move", b'{"ok": false, "error": "busy"}', "move.message is missing"),
        # a refusal that reads as an acknowledgement with json's last-key-wins
        (
            "abort",
            b'{"ok": false, "error": "idle", "message": "no", "ok": true, "aborting": true}',
            'abort is ambiguous (the key "ok" is given twice)',
        ),
        (
            "move",
            b'{"ok": true, "run_dir": "r", "x": [{"a": 1, "a": 2}]}',
            'move is ambiguous (the key "a" is given twice)',
        ),
    ],
)
def test_a_malformed_reply_names_its_fault(op: str, raw: bytes, said: str) -> None:
    with pytest.raises(MalformedReplyError) as caught:
        parse_reply(op, raw)
    assert str(caught.value).startswith(f"malformed reply from the service: {said}")


def test_a_refusal_keeps_its_code_and_line() -> None:
    raw = b'{"ok": false, "error": "idle", "message": "no move is running"}'
    with pytest.raises(ServiceRefusedError, match="no move is running") as caught:
        parse_reply("abort", raw)
    assert caught.value.code == "idle" and caught.value.exit_code == 2


def _read_as_a_client_does(op: str, reply: dict[str, Any]) -> None:
    """What `prctl status`, `move` and `abort` read of a reply that passed."""
    if op == "status":
        status_lines(reply)
        last = reply.get("last")
        if last is not None:
            _ = (last["summary"], last["status"], int(last["exit_code"]))
    elif op == "move":
        str(reply["run_dir"])


def _broken(data: st.DataObject, doc: Any) -> Any:
    """`doc` with one value somewhere in it replaced by arbitrary JSON, or a key dropped."""
    if not isinstance(doc, dict | list) or not doc or data.draw(st.booleans()):
        return data.draw(JSON)
    if isinstance(doc, dict):
        key = data.draw(st.sampled_from(sorted(doc)))
        if data.draw(st.booleans()):
            return {k: v for k, v in doc.items() if k != key}
        return doc | {key: _broken(data, doc[key])}
    i = data.draw(st.integers(0, len(doc) - 1))
    return [*doc[:i], _broken(data, doc[i]), *doc[i + 1 :]]


@settings(max_examples=400)
@given(data=st.data(), op=st.sampled_from(sorted(VALID)))
def test_a_broken_field_is_caught_before_a_client_reads_it(data: st.DataObject, op: str) -> None:
    reply = _broken(data, {"ok": True, **data.draw(st.sampled_from(VALID[op]))})
    try:
        checked = parse_reply(op, json.dumps(reply).encode())
    except CLIENT_ERRORS:
        return
    _read_as_a_client_does(op, checked)


@settings(max_examples=300)
@given(op=st.sampled_from(sorted(VALID)), raw=st.binary(max_size=300) | JSON.map(line))
def test_arbitrary_bytes_are_a_reply_or_a_clients_error(op: str, raw: bytes) -> None:
    try:
        checked = parse_reply(op, raw)
    except CLIENT_ERRORS:
        return
    _read_as_a_client_does(op, checked)


@pytest.fixture
def fake_service(tmp_path: Path) -> Iterator[tuple[Path, list[bytes]]]:
    """A socket that answers each request line with the next of the replies it is given."""
    path = tmp_path / "fake.sock"
    replies: list[bytes] = []
    server = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    server.bind(str(path))
    server.listen()
    server.settimeout(0.2)
    stop = threading.Event()

    def serve() -> None:
        while not stop.is_set():
            try:
                conn, _ = server.accept()
            except TimeoutError:
                continue
            with conn, conn.makefile("rb") as requests:
                for _request in requests:
                    conn.sendall((replies.pop(0) if replies else b"{}") + b"\n")

    thread = threading.Thread(target=serve, daemon=True)
    thread.start()
    yield path, replies
    stop.set()
    thread.join()
    server.close()


@pytest.mark.parametrize(
    ("args", "reply", "said"),
    [
        (("status",), b"not json", "status is not JSON"),
        (("status",), b"[]", "status is not an object"),
        (("status",), line({"state": "idle"}), "status.rig is missing"),
        (("abort",), b'{"ok": true}', "abort.aborting is missing"),
        (("move", "--rig", "fast", "--x", "1", "--y", "1"), line({}), "move.run_dir is missing"),
        (("move", "--rig", "fast", "--x", "1", "--y", "1"), b"7", "move is not an object"),
    ],
)
def test_a_client_facing_a_malformed_reply_exits_1_with_one_line(
    fake_service: tuple[Path, list[bytes]], args: tuple[str, ...], reply: bytes, said: str
) -> None:
    path, replies = fake_service
    if args[0] != "status":
        # move and abort first ask which rig the service serves
        replies.append(line(IDLE.to_json()))
    replies.append(reply)
    result = prctl(*args, "--socket", path, timeout=30)
    assert result.returncode == 1, result.stderr
    assert one_error_line(result).startswith(f"error: malformed reply from the service: {said}")


def test_abort_exits_0_on_an_acknowledgement(fake_service: tuple[Path, list[bytes]]) -> None:
    path, replies = fake_service
    replies += [line(IDLE.to_json()), line(Aborting(None).to_json())]
    result = prctl("abort", "--socket", path, timeout=30)
    assert result.returncode == 0, result.stderr
    assert result.stdout == "aborted before its first tick; nothing moved\n"


def test_a_refusal_with_control_characters_is_printed_as_one_inert_line(
    fake_service: tuple[Path, list[bytes]],
) -> None:
    path, replies = fake_service
    message = "no move\x1b[2J\x1b[31m is running\nerror: forged second line\r\x07"
    replies += [line(IDLE.to_json()), line({"ok": False, "error": "idle", "message": message})]
    result = prctl("abort", "--socket", path, timeout=30)
    assert result.returncode == 2, result.stderr
    said = one_error_line(result)
    assert said == (
        "error: no move\\x1b[2J\\x1b[31m is running\\nerror: forged second line\\r\\x07"
    )


def test_every_text_of_a_reply_is_made_printable() -> None:
    reply = parse_reply("status", line(IDLE.to_json() | {"rig": "fa\x1bst\u2028"}))
    assert reply["rig"] == "fa\\x1bst\\u2028"
