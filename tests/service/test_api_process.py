"""The API process's side: the snapshot it reads, and how little reaches the loop process.

The loop process is played by the test: it reads the channel, publishes snapshots and
answers, so that every message crossing the channel is counted.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import socket
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from prctl.config import load_rig
from prctl.runner import Target
from prctl.service import api_process, channel, messages
from prctl.service.api_process import PUBLISHED_AT, LoopLink
from prctl.service.controller import MoveSettings
from prctl.service.messages import AbortCall, JobReply, MoveCall, Replied, ToLoop
from prctl.service.protocol import RequestError, encode
from prctl.service.replies import Aborting, Started
from prctl.service.snapshot import SIZE, Snapshot, SnapshotTooLargeError

#: multi-process: the service's API process
pytestmark = pytest.mark.slow

MOVE: dict[str, Any] = {"run_dir": "runs/r1", "label": "x", "aborting": False, "progress": None}


def status(**fields: Any) -> dict[str, Any]:
    base = {"state": "idle", "stopping": False, "inputs": None, "last": None}
    return base | fields | {PUBLISHED_AT: 0.0}


class FakeLoop:
    """The loop process: counts the messages, answers aborts (publishing `aborting`)
    and moves (after `release`)."""

    def __init__(self, snapshot: Snapshot) -> None:
        self.snapshot = snapshot
        self.sock, self.theirs = channel.pair()
        self.received: list[ToLoop] = []
        self.release = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def publish(self, fields: dict[str, Any]) -> None:
        self.snapshot.publish(encode(fields))

    def _run(self) -> None:
        while (got := channel.receive(self.sock, messages.to_loop)) is not None:
            call = got[0]
            self.received.append(call)
            reply: JobReply
            if isinstance(call, AbortCall):
                self.publish(status(state="moving", move=MOVE | {"aborting": True}))
                reply = Aborting(MOVE["run_dir"])
            else:
                self.release.wait(5)
                reply = Started(MOVE["run_dir"])
            channel.send(self.sock, Replied(call.id, reply))

    def close(self) -> None:
        self.sock.shutdown(socket.SHUT_RDWR)  # wakes the reader
        self.sock.close()
        self._thread.join(2)


@pytest.fixture
def loop() -> Iterator[tuple[FakeLoop, LoopLink]]:
    snapshot = Snapshot()
    fake = FakeLoop(snapshot)
    link = LoopLink(fake.theirs, snapshot, load_rig("prototype"), MoveSettings(Path("runs"), ""))
    yield fake, link
    fake.close()


def test_many_aborts_at_once_cross_to_the_loop_once(loop: tuple[FakeLoop, LoopLink]) -> None:
    fake, link = loop
    fake.publish(status(state="moving", move=MOVE))
    replies: list[dict[str, Any]] = []
    threads = [
        threading.Thread(target=lambda: replies.append(link.abort("x").to_json()))
        for _ in range(20)
    ]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert replies == [{"aborting": True, "run_dir": "runs/r1"}] * 20
    assert [type(m) for m in fake.received] == [AbortCall]


def test_an_abort_with_no_move_never_reaches_the_loop(loop: tuple[FakeLoop, LoopLink]) -> None:
    fake, link = loop
    fake.publish(status())
    with pytest.raises(RequestError, match="no move is running"):
        link.abort("x")
    assert fake.received == []


def test_while_a_move_is_handed_over_others_are_busy_here(
    loop: tuple[FakeLoop, LoopLink],
) -> None:
    fake, link = loop
    fake.publish(status())
    first = threading.Thread(target=link.move, args=(Target(0.0, 0.0), "feedforward", None, "a"))
    first.start()
    deadline = time.monotonic() + 10
    while not fake.received:  # the first is in the loop's hands
        assert time.monotonic() < deadline
        time.sleep(0.01)
    with pytest.raises(RequestError, match="being handed over"):
        link.zero()
    fake.release.set()
    first.join(5)
    fake.publish(status(state="moving", move=MOVE))
    with pytest.raises(RequestError, match=r"a move is running \(runs/r1\)"):
        link.move(Target(0.0, 0.0), "feedforward", None, "b")
    assert [type(m) for m in fake.received] == [MoveCall]


def test_a_job_the_loop_does_not_answer_in_time_fails_here(
    loop: tuple[FakeLoop, LoopLink], monkeypatch: pytest.MonkeyPatch
) -> None:
    fake, link = loop
    fake.publish(status())
    monkeypatch.setattr(api_process, "ANSWER_TIMEOUT_S", 0.05)
    with pytest.raises(RequestError) as info:
        link.zero()  # the fake loop holds it until released
    assert (info.value.code, info.value.message) == (
        "failed",
        "no answer from the loop process in 0.05 s",
    )
    fake.release.set()  # its late answer is dropped: the next job is served
    assert link.move(Target(0.0, 0.0), "feedforward", None, "b") == Started(MOVE["run_dir"])


def test_status_comes_from_the_snapshot_with_the_inputs_aged(
    loop: tuple[FakeLoop, LoopLink],
) -> None:
    fake, link = loop
    inputs = {"age_s": 0.25, "ai_v": [0.0] * 4, "theta_rad": 0.0, "xoa_m": 0.0}
    fake.publish(status(inputs=inputs))
    got = link.status().to_json()
    assert PUBLISHED_AT not in got and got["state"] == "idle"
    # published at monotonic 0.0: aged by the whole time since
    assert got["inputs"]["age_s"] > 1.0
    assert fake.received == []


#: how many times the writer is stopped, each time most likely mid-write
WRITER_STOPS = 5


def test_a_snapshot_is_never_read_torn_even_from_a_writer_stopped_mid_write() -> None:
    snapshot = Snapshot()
    stop = multiprocessing.get_context("fork").Event()

    def write() -> None:
        # back to back, so that the writer is mid-copy nearly always: each read overlaps
        # a write, and a stop of the process most likely holds the block torn
        n = 0
        while not stop.is_set():
            n += 1
            snapshot.publish(bytes([n % 251]) * (SIZE - 64 - n % 1000))

    def preempt(pid: int) -> None:
        # as a loaded machine's scheduler may do to a writer: off the CPU for 0.2 s
        for _ in range(WRITER_STOPS):
            time.sleep(0.05)
            os.kill(pid, signal.SIGSTOP)
            time.sleep(0.2)
            os.kill(pid, signal.SIGCONT)

    writer = multiprocessing.get_context("fork").Process(target=write)
    writer.start()
    assert writer.pid is not None
    preempting = threading.Thread(target=preempt, args=(writer.pid,))
    preempting.start()
    try:
        read = 0
        while preempting.is_alive():
            payload = snapshot.read()
            if payload:
                assert payload == payload[:1] * len(payload)
                read += 1
    finally:
        preempting.join()
        stop.set()
        writer.join(5)
    assert read > WRITER_STOPS
    assert writer.exitcode == 0


def test_a_snapshot_too_large_is_refused() -> None:
    with pytest.raises(SnapshotTooLargeError):
        Snapshot().publish(b"x" * SIZE)
