"""The typed replies put on the wire exactly the JSON the clients read."""

from __future__ import annotations

from dataclasses import replace

from prctl.runner import Target
from prctl.service.protocol import ok
from prctl.service.replies import (
    Aborting,
    IdleInputs,
    MoveStatus,
    Runs,
    Started,
    Status,
    Zeroed,
)

IDLE = Status(
    state="idle",
    stopping=False,
    rig="prototype",
    rig_source="/etc/prctl/prototype.toml",
    board="sim://",
    board_error=None,
    inputs=None,
    last=None,
)


def test_an_idle_status_has_no_move_key_and_keeps_its_key_order() -> None:
    inputs = IdleInputs(age_s=0.25, ai_v=[0.0, 1.5, 0.0, 2.5], theta_rad=0.0, xoa_m=0.1)
    wire = ok(**replace(IDLE, inputs=inputs).to_json())
    assert wire == (
        b'{"ok":true,"state":"idle","stopping":false,"rig":"prototype",'
        b'"rig_source":"/etc/prctl/prototype.toml","board":"sim://",'
        b'"board_error":null,"inputs":{"age_s":0.25,"ai_v":[0.0,1.5,0.0,2.5],'
        b'"theta_rad":0.0,"xoa_m":0.1},"last":null}\n'
    )


def test_a_moving_status_ends_with_the_move() -> None:
    move = MoveStatus(
        run_dir=None,
        label="x=1, y=2",
        target=Target(0.0254, 0.0508),
        mode="pid",
        aborting=True,
        progress=None,
    )
    wire = ok(**replace(IDLE, state="moving", move=move).to_json())
    assert wire.endswith(
        b'"last":null,"move":{"run_dir":null,"label":"x=1, y=2",'
        b'"target":{"x_m":0.0254,"y_m":0.0508},"mode":"pid","aborting":true,"progress":null}}\n'
    )


def test_the_job_answers() -> None:
    assert (
        ok(**Started("runs/r1").to_json()) == b'{"ok":true,"state":"started","run_dir":"runs/r1"}\n'
    )
    assert ok(**Zeroed().to_json()) == b'{"ok":true,"zeroed":true}\n'
    assert ok(**Aborting(None).to_json()) == b'{"ok":true,"aborting":true,"run_dir":null}\n'
    assert ok(**Runs([]).to_json()) == b'{"ok":true,"runs":[]}\n'
