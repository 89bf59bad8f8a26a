"""A service killed mid-move, then restarted: the move's record is listed `interrupted`."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from tests.service.live import Service
from tests.sim.runs import meta

#: multi-process: a service restarted
pytestmark = pytest.mark.slow


def test_a_record_left_running_by_a_killed_service_is_listed_interrupted(
    tmp_path: Path,
) -> None:
    for name in ("first", "second"):
        (tmp_path / name).mkdir()
    first = Service(tmp_path / "first")
    try:
        first.wait_ready()
        run_dir = first.start_move(move_time="10 s")
        (listed,) = first.call("runs", limit=1)["runs"]
        assert listed["dir"] == str(run_dir) and listed["status"] == "running"
    finally:
        first.kill()
    assert meta(run_dir)["status"] == "running"  # nobody was left to end it
    second = Service(tmp_path / "second")
    try:
        # the killed service's record, in the runs dir of the one that replaces it
        shutil.copytree(run_dir, second.runs / run_dir.name)
        second.wait_ready()
        (listed,) = second.call("runs", limit=1)["runs"]
        assert listed["dir"] == str(second.runs / run_dir.name)
        assert listed["status"] == "interrupted"
        assert listed["reason"] == "the process recording the move ended before the move did"
    finally:
        assert second.stop() == 0, second.output()
