"""The controller in-process: jobs, answers, refusals, idle reads; moves in virtual time.

Also behind the loop process's end of the channel, with the API process's link at the
other end, as `prctl serve` joins them (there, in two processes).
"""

from __future__ import annotations

import json
import socket
import threading
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path

import pytest

from prctl.boards.registry import open_board
from prctl.boards.sim.board import SimBoard
from prctl.clock import VirtualClock
from prctl.config import RigConfig, load_rig
from prctl.errors import BoardError
from prctl.plan.moveplan import home_pose
from prctl.runner import Target
from prctl.service import channel
from prctl.service.api_process import LoopLink
from prctl.service.controller import Controller, MoveSettings
from prctl.service.daemon import snapshot_publisher
from prctl.service.handlers import Handlers
from prctl.service.loop_end import LoopEnd
from prctl.service.messages import AbortCall, Message, MoveCall, Replied, ZeroCall
from prctl.service.protocol import AbortRequest, MoveRequest, RequestError, ZeroRequest, ok
from prctl.service.replies import Started, Zeroed
from prctl.service.snapshot import Snapshot
from prctl.service.systemd import Notifier
from prctl.service.watchdog import WatchedBoard
from tests.service.live import wait_until

IN = 0.0254
THESIS = Target(0.1378 * IN, 0.1378 * IN)
#: how long a job's answer may take: a move's comes after its start pose and plan
ANSWER_S = 30


def move(controller: Controller, target: Target, label: str) -> Started:
    """A move handed over as the loop process's channel thread does, and its answer."""
    return controller.begin_move(target, "feedforward", None, label).answer.result(ANSWER_S)


def zero(controller: Controller) -> Zeroed:
    return controller.begin_zero().answer.result(ANSWER_S)


class ReadHook:
    """Called before every read of the board (as a `WatchedBoard`'s hook): runs `each`,
    and fails the read while `failing` is set."""

    def __init__(self) -> None:
        self.failing = False
        self.each: Callable[[], object] | None = None

    def __call__(self) -> None:
        if self.each is not None:
            self.each()
        if self.failing:
            raise BoardError("injected A/D failure")


@pytest.fixture(scope="module")
def rig() -> RigConfig:
    return load_rig("prototype")


@pytest.fixture
def clock() -> VirtualClock:
    # Moves on the simulated rig in virtual time run as fast as the CPU allows.
    return VirtualClock()


@pytest.fixture
def sim(rig: RigConfig, clock: VirtualClock) -> Iterator[SimBoard]:
    board = open_board("sim://", rig, clock)
    assert isinstance(board, SimBoard)
    with board:
        yield board


@pytest.fixture
def hook() -> ReadHook:
    return ReadHook()


@pytest.fixture
def snapshot() -> Iterator[Snapshot]:
    block = Snapshot()
    yield block
    block.close()


@contextmanager
def serving(
    rig: RigConfig, clock: VirtualClock, board: WatchedBoard, snapshot: Snapshot, runs: Path
) -> Iterator[Controller]:
    settings = MoveSettings(runs, "sim://")
    publish = snapshot_publisher(snapshot)
    ctl = Controller(rig, board, clock, Notifier({}), settings, on_status=publish)
    ctl.start()
    yield ctl
    ctl.stop("test over", timeout=10)
    assert not ctl.alive


@pytest.fixture
def controller(
    rig: RigConfig,
    clock: VirtualClock,
    sim: SimBoard,
    hook: ReadHook,
    snapshot: Snapshot,
    tmp_path: Path,
) -> Iterator[Controller]:
    with serving(rig, clock, WatchedBoard(sim, hook), snapshot, tmp_path) as ctl:
        yield ctl


@pytest.fixture
def sent(monkeypatch: pytest.MonkeyPatch) -> list[type]:
    """The type of every message sent on any channel during the test."""
    types: list[type] = []
    send = channel.send

    def spy(sock: socket.socket, message: Message, fds: Sequence[int] = ()) -> bool:
        types.append(type(message))
        return send(sock, message, fds)

    monkeypatch.setattr(channel, "send", spy)
    return types


@pytest.fixture
def link(rig: RigConfig, controller: Controller, snapshot: Snapshot) -> Iterator[LoopLink]:
    """The API process's link to `controller`, through the loop process's end."""
    loop_sock, api_sock = channel.pair()
    end = LoopEnd(loop_sock, controller)
    end.start()
    yield LoopLink(api_sock, snapshot, rig, controller.settings)
    end.close()
    api_sock.close()


def hold_the_move(controller: Controller, hook: ReadHook) -> threading.Event:
    """Hold the control thread at its first board read after the move's first tick (the
    move answered, its run directory made) until the event returned is set."""
    go = threading.Event()

    def each() -> None:
        running = controller.status().move
        if running is not None and running.run_dir is not None:
            go.wait(ANSWER_S)

    hook.each = each
    return go


def test_a_move_is_answered_once_started_and_ends_as_the_last_outcome(
    controller: Controller,
) -> None:
    reply = move(controller, THESIS, "the thesis's point")
    assert reply.to_json() == {"state": "started", "run_dir": reply.run_dir}
    run_dir = Path(reply.run_dir)
    assert (run_dir / "meta.json").exists()
    wait_until(lambda: controller.status().state == "idle", 30, "the move to end")
    status = controller.status()
    last = status.last
    assert last is not None
    assert (last["dir"], last["status"], last["exit_code"]) == (str(run_dir), "completed", 0)
    assert last["summary"][0] == "completed"
    assert last["target"] == {"x_m": THESIS.x_m, "y_m": THESIS.y_m}
    ok(**status.to_json())  # strict JSON: no NaN anywhere


def test_a_status_mid_move_is_strict_json(controller: Controller, hook: ReadHook) -> None:
    seen: list[bytes] = []
    # at every board read of the move, a status as the API encodes it (NaN would raise)
    hook.each = lambda: seen.append(ok(**controller.status().to_json()))
    move(controller, THESIS, "thesis")
    wait_until(lambda: controller.status().state == "idle", 30, "the move to end")
    hook.each = None
    moving = [reply for reply in seen if b'"state":"moving"' in reply]
    assert len(moving) > 300
    assert b'"stage":"start"' in moving[0] and b'"stage":"settle"' in moving[-1]


def test_a_refused_move_frees_the_controller_before_the_answer(controller: Controller) -> None:
    with pytest.raises(RequestError) as info:
        move(controller, Target(0.0, 2 * IN), "out of reach")
    assert info.value.code == "bad-request"
    assert "out of reach" in info.value.message
    # the next request is served at once, not refused as busy
    assert controller.status().state == "idle"
    assert zero(controller).to_json() == {"zeroed": True}


def test_a_board_failure_before_the_first_tick_fails_the_request(
    controller: Controller, hook: ReadHook
) -> None:
    hook.failing = True
    with pytest.raises(RequestError) as info:
        move(controller, THESIS, "thesis")
    assert info.value.code == "failed"
    assert info.value.message == "board error: injected A/D failure"
    assert controller.status().last is None  # no run was made


def test_a_move_asking_for_a_pacing_the_board_lacks_is_refused(controller: Controller) -> None:
    job = controller.begin_move(THESIS, "feedforward", None, "thesis", "board")
    with pytest.raises(RequestError) as info:
        job.answer.result(ANSWER_S)
    assert info.value.code == "bad-request"
    assert info.value.message.startswith("--pacing board: sim:// has no pacer")
    assert controller.status().state == "idle"


def test_a_board_paced_move_is_served_and_feeds_the_watchdog_at_each_poll(
    rig: RigConfig, clock: VirtualClock, snapshot: Snapshot, tmp_path: Path
) -> None:
    pings: list[float] = []
    paced = open_board("sim://?pacing=board", rig, clock)
    board = WatchedBoard(paced, lambda: pings.append(clock.now()))
    with serving(rig, clock, board, snapshot, tmp_path) as controller:
        reply = controller.begin_move(THESIS, "feedforward", None, "thesis", "board").answer
        run_dir = Path(reply.result(ANSWER_S).run_dir)
        wait_until(lambda: controller.status().state == "idle", 30, "the move to end")
    meta = json.loads((run_dir / "meta.json").read_text())
    assert meta["status"] == "completed" and meta["pacing"]["used"] == "board"
    # the polls, not only the start pose's reads, fed it: pings all through the move
    polls = [t for t in pings if t > pings[0] + 0.5]
    assert len(polls) >= meta["pacing"]["polls"] - 60


def test_abort_with_no_move_is_refused_idle(controller: Controller) -> None:
    with pytest.raises(RequestError) as info:
        controller.abort("why not")
    assert info.value.code == "idle"


def test_idle_reads_show_the_pose_the_loopback_and_a_failing_board(
    rig: RigConfig, controller: Controller, sim: SimBoard, hook: ReadHook
) -> None:
    wait_until(lambda: controller.status().inputs is not None, 3, "an idle read")
    inputs = controller.status().inputs
    assert inputs is not None
    assert inputs.ai_v[0] == inputs.ai_v[2] == 0.0
    assert inputs.theta_rad == pytest.approx(0.0, abs=1e-3)
    assert inputs.xoa_m == pytest.approx(home_pose(rig).xoa, abs=1e-4)
    sim.write_outputs(1.25, -0.5)  # as if the D/A were left driving

    def loopback() -> bool:
        inputs = controller.status().inputs
        assert inputs is not None
        return bool([inputs.ai_v[0], inputs.ai_v[2]] == pytest.approx([1.25, -0.5], abs=0.01))

    wait_until(loopback, 3, "the D/A read back")
    hook.failing = True
    wait_until(lambda: controller.status().board_error is not None, 3, "the failure")
    assert controller.status().board_error == "injected A/D failure"
    hook.failing = False
    wait_until(lambda: controller.status().board_error is None, 3, "the recovery")


def test_a_job_while_a_move_runs_is_refused_busy_naming_the_move(
    controller: Controller, hook: ReadHook
) -> None:
    go = hold_the_move(controller, hook)
    try:
        started = move(controller, THESIS, "thesis")
        with pytest.raises(RequestError) as info:
            controller.begin_zero()
    finally:
        go.set()
    assert (info.value.code, info.value.message) == (
        "busy",
        f"a move is running ({started.run_dir}); wait for it to end, or abort it",
    )


def test_behind_the_channel_every_call_and_answer_crosses_as_a_typed_message(
    link: LoopLink, controller: Controller, hook: ReadHook, sent: list[type]
) -> None:
    handlers = Handlers(link)
    go = hold_the_move(controller, hook)
    try:
        started = json.loads(handlers(MoveRequest(op="move", x="0.1378", y="0.1378")))
        aborting = json.loads(handlers(AbortRequest(op="abort")))
    finally:
        go.set()
    assert started == {"ok": True, "state": "started", "run_dir": started["run_dir"]}
    assert aborting == {"ok": True, "aborting": True, "run_dir": started["run_dir"]}
    wait_until(lambda: controller.status().state == "idle", 30, "the move to end")
    last = controller.status().last
    assert last is not None and (last["dir"], last["status"]) == (started["run_dir"], "aborted")
    assert json.loads(handlers(ZeroRequest(op="zero"))) == {"ok": True, "zeroed": True}
    with pytest.raises(RequestError, match="no move is running"):
        handlers(AbortRequest(op="abort"))  # answered from the snapshot: nothing crosses
    assert sent == [MoveCall, Replied, AbortCall, Replied, ZeroCall, Replied]


def test_after_stop_new_work_is_refused(controller: Controller) -> None:
    controller.stop("stopping for the test", timeout=10)
    assert not controller.alive
    with pytest.raises(RequestError) as info:
        controller.begin_zero()
    assert (info.value.code, info.value.message) == ("busy", "the service is stopping")
