"""`prctl move`, `status` and `abort` against a live service, as an operator runs them."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from tests.service.live import MOVE_TIME, Service, wait_until
from tests.sim.runs import meta
from tests.unit.cli import one_error_line, prctl

#: multi-process: the clients against a running service
pytestmark = pytest.mark.slow


def client(service: Service, command: str, *args: str) -> subprocess.CompletedProcess[str]:
    return prctl(command, "--socket", service.socket, *args)


class MoveClient:
    """`prctl move` running in the background, to interrupt or abort from outside."""

    def __init__(self, service: Service, *args: str) -> None:
        self.service = service
        self.process = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "prctl",
                "move",
                "--rig",
                "fast",
                "--socket",
                str(service.socket),
                "--x",
                "0.1378",
                "--y",
                "0.1378",
                *args,
            ],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )

    def wait_moving(self) -> str:
        """The run directory, once the move's loop is running."""
        found: list[str] = []

        def moving() -> bool:
            move = self.service.call("status").get("move")
            if move and move["run_dir"] and (move["progress"] or {}).get("stage") == "move":
                found.append(move["run_dir"])
            # a client that ended without a move fails the test now, with its words
            assert found or self.process.poll() is None, self.process.communicate()
            return bool(found)

        # a client's start (an interpreter, its imports) takes seconds on a loaded machine
        wait_until(moving, 60, "the client's move to start")
        return found[0]

    def finish(self) -> tuple[int, str, str]:
        out, err = self.process.communicate(timeout=30)
        return self.process.returncode, out, err


def test_move_completes_and_prints_the_run_dir(service: Service) -> None:
    result = client(
        service, "move", "--rig", "fast", "--x", "0.1378", "--y", "0.1378", "--move-time", MOVE_TIME
    )
    assert result.returncode == 0, result.stderr
    lines = result.stdout.strip().splitlines()
    run_dir = Path(lines[-1])
    # what `prctl run` shows before its move
    assert lines[:2] == [
        "board: sim:// (simulated)",
        "target: picture point x 0.1378 in, y 0.1378 in (3.500 mm, 3.500 mm; as given)",
    ]
    assert lines[2].startswith("start: theta +0.00000 rad, xoa 3.346")
    assert lines[3].startswith("planned: theta -0.07786 rad, xoa 3.2139 in (81.633 mm)")
    assert lines[4].startswith("table: ") and lines[5] == f"moving: {run_dir}"
    assert "completed" in lines
    assert "outputs zeroed: yes" in lines
    assert meta(run_dir)["status"] == "completed"
    status = client(service, "status")
    assert status.returncode == 0
    assert status.stdout.splitlines()[0] == "fast (board sim://): idle"
    assert f"last move: completed ({run_dir})" in status.stdout


def test_move_without_x_and_y_sends_the_rigs_default(service: Service) -> None:
    # by path, as the client looks the rig up the way the service does
    result = client(service, "move", "--rig", str(service.rig), "--move-time", MOVE_TIME)
    assert result.returncode == 0, result.stderr
    lines = result.stdout.strip().splitlines()
    said = "target: picture point x 3.5 mm, y 3.5 mm (the rig's default move)"
    assert lines[1] == said and lines.count(said) == 2
    assert meta(Path(lines[-1]))["target"] == {
        "x_m": 3.5e-3,
        "y_m": 3.5e-3,
        "x": "3.5 mm",
        "y": "3.5 mm",
    }


def test_move_with_socket_alone_moves_the_services_rig_to_its_default(service: Service) -> None:
    result = client(service, "move", "--move-time", MOVE_TIME)
    assert result.returncode == 0, result.stderr
    assert "x 3.5 mm, y 3.5 mm (the rig's default move)" in result.stdout
    assert meta(Path(result.stdout.strip().splitlines()[-1]))["rig"] == "fast"


@pytest.mark.parametrize("command", ["move", "status", "abort"])
def test_a_client_naming_another_rig_is_refused_and_nothing_moves(
    service: Service, command: str
) -> None:
    before = set(service.runs.glob("*"))
    result = client(service, command, "--rig", "model")
    assert result.returncode == 2
    assert one_error_line(result) == (
        f"error: --rig: the service on {service.socket} serves rig 'fast', not 'model'; "
        "nothing moved: give --rig fast, or the socket of model's service"
    )
    assert set(service.runs.glob("*")) == before


def test_a_client_needs_a_rig_or_a_socket() -> None:
    result = prctl("status")
    assert result.returncode == 2
    assert one_error_line(result).startswith("error: --rig: give the rig whose service to use")


@pytest.mark.parametrize(("given", "missing"), [("--x", "--y"), ("--y", "--x")])
def test_move_refuses_one_coordinate_alone_before_asking_the_service(
    tmp_path: Path, given: str, missing: str
) -> None:
    result = prctl("move", "--rig", "prototype", given, "1", "--socket", tmp_path / "none.sock")
    assert result.returncode == 2
    assert one_error_line(result).startswith(f"error: {missing}: missing while {given} is given")


def test_status_while_moving_and_abort_ends_the_move_client_with_1(service: Service) -> None:
    mover = MoveClient(service, "--move-time", "10 s")  # aborted long before its end
    run_dir = mover.wait_moving()
    status = client(service, "status")
    assert status.returncode == 0
    lines = status.stdout.splitlines()
    assert lines[0] == "fast (board sim://): moving"
    assert (
        lines[1]
        == f"move to x 0.1378 in (3.500 mm), y 0.1378 in (3.500 mm) (feedforward): {run_dir}"
    )
    assert lines[2].startswith("t=") and " move " in lines[2]
    as_json = json.loads(client(service, "status", "--json").stdout)
    assert as_json["state"] == "moving" and as_json["move"]["run_dir"] == run_dir

    aborted = client(service, "abort")
    assert aborted.returncode == 0, aborted.stderr
    assert "aborted: abort requested over the API" in aborted.stdout
    assert aborted.stdout.strip().splitlines()[-1] == run_dir
    code, out, err = mover.finish()
    assert code == 1, err
    assert "aborted: abort requested over the API" in out
    assert "outputs zeroed: yes" in out
    assert out.strip().splitlines()[-1] == run_dir

    nothing = client(service, "abort")
    assert nothing.returncode == 2
    assert one_error_line(nothing) == "error: no move is running; nothing to abort"


def test_ctrl_c_on_the_move_client_aborts_the_move_and_exits_130(service: Service) -> None:
    mover = MoveClient(service, "--move-time", "10 s")  # aborted long before its end
    run_dir = mover.wait_moving()
    mover.process.send_signal(signal.SIGINT)
    code, out, err = mover.finish()
    assert code == 130, err
    m = meta(Path(run_dir))
    assert m["status"] == "aborted" and m["outputs_zeroed"] is True
    assert out.strip().splitlines()[-1] == run_dir
    assert service.call("status")["state"] == "idle"


def test_a_refused_move_exits_2_with_the_services_line(service: Service) -> None:
    result = client(service, "move", "--rig", "fast", "--x", "0.1", "--y", "2")
    assert result.returncode == 2
    assert "out of reach" in one_error_line(result)


@pytest.mark.parametrize(
    "args",
    [
        ("status",),
        ("abort",),
        ("move", "--rig", "fast", "--x", "0.1", "--y", "0.1"),
    ],
)
def test_no_service_is_one_clear_line_and_exit_2(tmp_path: Path, args: tuple[str, ...]) -> None:
    result = prctl(*args, "--socket", tmp_path / "none.sock")
    assert result.returncode == 2
    line = one_error_line(result)
    assert f"no prctl service for this rig: {tmp_path / 'none.sock'} does not exist" in line
    # the unit is the rig's, never one named after the socket file; --socket was given
    unit = "prctl@fast.socket`" if "--rig" in args else "prctl@RIG.socket` (RIG: the rig's name)"
    assert f"systemctl enable --now {unit}" in line
    assert "give --socket" not in line


def test_the_default_socket_is_the_rigs_under_run_prctl() -> None:
    result = prctl("status", "--rig", "no-such-rig")
    assert result.returncode == 2
    line = one_error_line(result)
    assert "/run/prctl/no-such-rig.sock" in line
    assert "prctl@no-such-rig.socket`, or give --socket PATH if it listens elsewhere" in line
