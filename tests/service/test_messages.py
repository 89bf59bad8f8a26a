"""Only typed messages cross the service's channel, each arriving as the type it left as."""

from __future__ import annotations

import socket
from collections.abc import Iterator

import pytest

from prctl.errors import ApiErrorCode
from prctl.runner import Target
from prctl.service import channel, messages
from prctl.service.messages import (
    MESSAGE_TYPES,
    AbortCall,
    Message,
    MoveCall,
    Ready,
    Refused,
    Replied,
    ZeroCall,
    busy_refusal,
)
from prctl.service.replies import Aborting, Started, State, Zeroed

IN = 0.0254
#: one of each message, with values a JSON float must carry to the last bit
EXAMPLES: list[Message] = [
    MoveCall(1, Target(0.1378 * IN, 0.1 / 3, "0.1378", "3.5 mm"), "pid", 1.5, "x 0.1378 in"),
    MoveCall(2, Target(0.0, -0.0), "feedforward", None, ""),
    MoveCall(3, Target(0.0, 0.0), "feedforward", None, "", "board"),
    ZeroCall(3),
    AbortCall(4),
    Ready(),
    Replied(5, Started("runs/2024-01-01T00-00-00")),
    Replied(6, Zeroed()),
    Replied(7, Aborting(None)),
    Replied(8, Aborting("runs/r1")),
    Refused(9, ApiErrorCode.BUSY, "the service is stopping"),
]


@pytest.fixture
def ends() -> Iterator[tuple[socket.socket, socket.socket]]:
    loop, api = channel.pair()
    yield loop, api
    loop.close()
    api.close()


def test_the_examples_hold_every_message_type() -> None:
    assert {type(m) for m in EXAMPLES} == set(MESSAGE_TYPES)


@pytest.mark.parametrize("message", EXAMPLES, ids=lambda m: type(m).__name__)
def test_each_message_arrives_as_it_was_sent(
    message: Message, ends: tuple[socket.socket, socket.socket]
) -> None:
    loop, api = ends
    to_loop = isinstance(message, MoveCall | ZeroCall | AbortCall)
    sender, receiver = (api, loop) if to_loop else (loop, api)
    assert channel.send(sender, message)
    received = channel.receive(receiver, messages.to_loop if to_loop else messages.from_loop)
    assert received is not None
    assert type(received[0]) is type(message)
    assert received[0] == message


@pytest.mark.parametrize(
    "thing", [{"kind": "zero", "id": 1}, {"op": "abort", "id": 1}, Started("runs/r1"), None]
)
def test_anything_but_a_message_is_refused_and_nothing_is_sent(
    thing: object, ends: tuple[socket.socket, socket.socket]
) -> None:
    loop, api = ends
    with pytest.raises(TypeError, match="only the service's messages cross its channel"):
        channel.send(api, thing)  # type: ignore[arg-type]
    loop.setblocking(False)
    with pytest.raises(BlockingIOError):
        loop.recv(channel.MAX_MESSAGE)


def test_each_end_reads_only_what_comes_its_way(ends: tuple[socket.socket, socket.socket]) -> None:
    loop, api = ends
    channel.send(api, ZeroCall(1))
    with pytest.raises(ValueError, match="a 'zero' message does not go this way"):
        channel.receive(loop, messages.from_loop)
    channel.send(loop, Ready())
    with pytest.raises(ValueError, match="a 'ready' message does not go this way"):
        channel.receive(api, messages.to_loop)


def test_a_send_to_a_gone_peer_is_false_and_a_read_is_none(
    ends: tuple[socket.socket, socket.socket],
) -> None:
    loop, api = ends
    loop.close()
    assert channel.send(api, ZeroCall(1)) is False
    assert channel.receive(api, messages.from_loop) is None


@pytest.mark.parametrize(
    ("stopping", "state", "run_dir", "message"),
    [
        (True, "idle", None, "the service is stopping"),
        (True, "moving", "runs/r1", "the service is stopping"),
        (
            False,
            "moving",
            "runs/r1",
            "a move is running (runs/r1); wait for it to end, or abort it",
        ),
        (False, "moving", None, "a move is running (measuring the start pose); wait for it"),
        (False, "zeroing", None, "the outputs are being zeroed; wait for it to end, or abort it"),
    ],
)
def test_the_busy_refusal(stopping: bool, state: State, run_dir: str | None, message: str) -> None:
    refusal = busy_refusal(stopping, state, run_dir)
    assert refusal is not None
    assert refusal.code == ApiErrorCode.BUSY
    assert refusal.message.startswith(message)


def test_idle_and_not_stopping_is_not_busy() -> None:
    assert busy_refusal(False, "idle", None) is None
