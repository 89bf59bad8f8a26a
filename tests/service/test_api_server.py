"""The API socket: requests validated, garbage answered or hung up on, never a crash."""

from __future__ import annotations

import contextlib
import json
import socket
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from prctl.service.protocol import (
    MAX_REQUEST,
    MoveRequest,
    Request,
    RequestError,
    ok,
    parse_request,
)
from prctl.service.server import ApiServer

#: multi-process: a service started per test
pytestmark = pytest.mark.slow


class Recorder:
    def __init__(self) -> None:
        self.requests: list[Request] = []
        self.lock = threading.Lock()

    def __call__(self, request: Request) -> bytes:
        with self.lock:
            self.requests.append(request)
        return ok(op=request.op)


@contextlib.contextmanager
def serving(tmp_path: Path, **caps: Any) -> Iterator[tuple[str, Recorder]]:
    path = str(tmp_path / "api.sock")
    listener = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    listener.bind(path)
    listener.listen()
    recorder = Recorder()
    api = ApiServer(listener, recorder, **caps)
    api.start()
    yield path, recorder
    api.stop()
    listener.close()


@pytest.fixture
def server(tmp_path: Path) -> Iterator[tuple[str, Recorder]]:
    """Small caps, for the tests of the caps."""
    with serving(
        tmp_path, deadline=1.0, max_connections=4, reserved=2, reserved_deadline=0.5
    ) as served:
        yield served


@pytest.fixture
def held_server(tmp_path: Path) -> Iterator[tuple[str, Recorder]]:
    """Small caps, and deadlines long enough that held connections stay held while a
    loaded machine runs the test's exchanges."""
    with serving(
        tmp_path, deadline=10.0, max_connections=4, reserved=2, reserved_deadline=10.0
    ) as served:
        yield served


@pytest.fixture
def roomy_server(tmp_path: Path) -> Iterator[tuple[str, Recorder]]:
    """The service's caps: a slow machine's lingering connection threads find room."""
    with serving(tmp_path) as served:
        yield served


def exchange(path: str, data: bytes, *, replies: int = 1) -> list[dict[str, object]]:
    with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as sock:
        sock.settimeout(5)
        sock.connect(path)
        sock.sendall(data)
        buffer = b""
        while buffer.count(b"\n") < replies:
            chunk = sock.recv(65536)
            if not chunk:
                break
            buffer += chunk
    return [json.loads(line) for line in buffer.splitlines()]


def test_requests_are_parsed_and_answered_in_order(server: tuple[str, Recorder]) -> None:
    path, recorder = server
    lines = b'{"op":"status"}\n{"op":"move","x":"0.1378","y":"3.5 mm"}\n{"op":"runs"}\n'
    assert exchange(path, lines, replies=3) == [
        {"ok": True, "op": "status"},
        {"ok": True, "op": "move"},
        {"ok": True, "op": "runs"},
    ]
    move = recorder.requests[1]
    assert isinstance(move, MoveRequest)
    assert (move.x, move.y, move.mode) == ("0.1378", "3.5 mm", "feedforward")


@pytest.mark.parametrize(
    ("line", "message"),
    [
        (b"not json", "not JSON"),
        (b'{"op":"fly"}', "op"),
        (b'{"op":"move","x":"1"}', "y: Field required"),
        (b'{"op":"move","x":"1","y":"1","mode":"fast"}', "mode"),
        (b'{"op":"status","extra":1}', "extra"),
        (b"[1,2]", "request"),
        (b"\xff\xfe", "not JSON"),
        # json keeps the last of a key given twice: this would be an abort
        (b'{"op":"status","op":"abort"}', 'the key "op" is given twice; give each key once'),
        (b'{"op":"move","x":"1","y":"1","move_time":{"s":1,"s":2}}', 'the key "s" is given'),
    ],
)
def test_bad_requests_get_an_error_reply(
    server: tuple[str, Recorder], line: bytes, message: str
) -> None:
    path, recorder = server
    (reply,) = exchange(path, line + b"\n")
    assert reply["ok"] is False
    assert reply["error"] == "bad-request"
    assert message in str(reply["message"])
    assert recorder.requests == []


def test_oversize_request_is_refused_and_hung_up(server: tuple[str, Recorder]) -> None:
    path, _ = server
    (reply,) = exchange(path, b'{"op":"status","pad":"' + b"x" * (MAX_REQUEST + 10))
    assert reply == {
        "ok": False,
        "error": "too-large",
        "message": f"request over {MAX_REQUEST} bytes",
    }


def test_half_sent_request_is_dropped_after_the_deadline(
    server: tuple[str, Recorder],
) -> None:
    path, recorder = server
    with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as sock:
        sock.settimeout(5)
        sock.connect(path)
        sock.sendall(b'{"op":"sta')
        assert sock.recv(100) == b""  # hung up, no reply
    assert recorder.requests == []
    assert exchange(path, b'{"op":"status"}\n') == [{"ok": True, "op": "status"}]


def test_trickling_does_not_extend_the_deadline(server: tuple[str, Recorder]) -> None:
    path, recorder = server
    with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as sock:
        sock.settimeout(5)
        sock.connect(path)
        started = time.monotonic()
        hung_up = False
        for byte in b'{"op":"status"':  # a byte every 0.1 s: 1.4 s in all, deadline 1 s
            try:
                sock.sendall(bytes([byte]))
            except OSError:
                hung_up = True
                break
            time.sleep(0.1)
        if not hung_up:
            assert sock.recv(100) == b""
        assert time.monotonic() - started < 3.0
    assert recorder.requests == []


def test_the_deadline_restarts_with_each_reply(server: tuple[str, Recorder]) -> None:
    path, _ = server
    with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as sock:
        sock.settimeout(5)
        sock.connect(path)
        for _ in range(3):  # 1.8 s on one connection, each request well within 1 s
            time.sleep(0.6)
            sock.sendall(b'{"op":"status"}\n')
            assert json.loads(sock.recv(100)) == {"ok": True, "op": "status"}


def hold(path: str, count: int) -> list[socket.socket]:
    held = []
    for _ in range(count):
        sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        sock.connect(path)
        sock.sendall(b'{"op":')  # and never more
        held.append(sock)
    return held


def test_with_every_ordinary_slot_held_status_and_abort_are_still_served(
    held_server: tuple[str, Recorder],
) -> None:
    path, recorder = held_server
    held = hold(path, 4)
    try:
        time.sleep(1.0)  # the four are accepted into the ordinary slots
        assert exchange(path, b'{"op":"abort"}\n') == [{"ok": True, "op": "abort"}]
        assert exchange(path, b'{"op":"status"}\n') == [{"ok": True, "op": "status"}]
        (reply,) = exchange(path, b'{"op":"zero"}\n')
        assert reply["error"] == "busy" and "only status and abort" in str(reply["message"])
        assert [r.op for r in recorder.requests] == ["abort", "status"]
    finally:
        for sock in held:
            sock.close()


def test_with_the_reserved_slots_held_too_the_longest_waiting_is_hung_up(
    held_server: tuple[str, Recorder],
) -> None:
    path, _ = held_server
    held = hold(path, 4)
    try:
        time.sleep(1.0)
        squatters = hold(path, 2)  # the two reserved slots
        time.sleep(1.0)
        assert exchange(path, b'{"op":"abort"}\n') == [{"ok": True, "op": "abort"}]
        squatters[0].settimeout(5)
        assert squatters[0].recv(100) == b""  # the oldest made room
    finally:
        for sock in held + squatters:
            sock.close()


def test_json_nested_60000_deep_is_a_bad_request(server: tuple[str, Recorder]) -> None:
    path, _ = server
    (reply,) = exchange(path, b'{"op":"status","x":' + b"[" * 60_000 + b"\n")
    assert reply == {"ok": False, "error": "bad-request", "message": "nested deeper than 8 levels"}


def test_a_handler_exception_is_an_error_reply(tmp_path: Path) -> None:
    def broken(request: Request) -> bytes:
        raise RuntimeError(f"boom on {request.op}")

    path = str(tmp_path / "s")
    listener = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    listener.bind(path)
    listener.listen()
    api = ApiServer(listener, broken)
    api.start()
    try:
        assert exchange(path, b'{"op":"status"}\n') == [
            {"ok": False, "error": "failed", "message": "RuntimeError: boom on status"}
        ]
    finally:
        api.stop()


@settings(
    max_examples=150,
    # the server is shared by the examples on purpose; the profile's too_slow as well
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(st.binary(max_size=2000))
def test_garbage_never_kills_the_server(roomy_server: tuple[str, Recorder], garbage: bytes) -> None:
    path, _ = roomy_server
    for reply in exchange(path, garbage + b"\n", replies=garbage.count(b"\n") + 1):
        assert set(reply) >= {"ok"}
    assert exchange(path, b'{"op":"status"}\n') == [{"ok": True, "op": "status"}]


FIELD_VALUES = st.one_of(
    st.none(), st.integers(-5, 2000), st.text(max_size=70), st.floats(allow_nan=False)
)


@settings(max_examples=200)
@given(
    st.sampled_from(["move", "status", "abort", "zero", "runs", "fly"]),
    st.dictionaries(
        st.sampled_from(["x", "y", "mode", "move_time", "limit", "junk"]), FIELD_VALUES, max_size=4
    ),
)
def test_parse_request_accepts_only_valid_shapes(op: str, fields: dict[str, object]) -> None:
    data = {"op": op, **fields}
    try:
        request = parse_request(json.dumps(data).encode())
    except RequestError as exc:
        assert exc.code == "bad-request"
    else:
        assert request.op == op
        assert "junk" not in fields
        if isinstance(request, MoveRequest):
            # a quantity is a string with its unit or a JSON number in the default unit
            assert all(isinstance(fields[key], str | int | float) for key in ("x", "y"))
            assert not any(isinstance(fields[key], bool) for key in ("x", "y"))


def test_brackets_inside_strings_are_not_nesting() -> None:
    request = parse_request(b'{"op":"move","x":"[[[[[[[[[[","y":"\\"{{{{{{{{{{"}')
    assert isinstance(request, MoveRequest)
    assert (request.x, request.y) == ("[[[[[[[[[[", '"{{{{{{{{{{')
