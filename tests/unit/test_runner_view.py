"""The operator's view: log lines while running."""

from __future__ import annotations

import io
import time

from prctl.runner.progress import Progress
from prctl.runner.view import LiveView, progress_line


def test_plain_view_logs_the_latest_progress_about_once_a_second() -> None:
    out = io.StringIO()
    p = Progress(
        stage="move",
        tick=99,
        ticks=461,
        t_s=0.99,
        theta_rad=-0.01,
        xoa_m=0.085,
        theta_sp_rad=-0.011,
        xoa_sp_m=0.0851,
        ao0_v=0.5,
        ao1_v=-0.25,
    )
    with LiveView(out, interactive=False, interval_s=0.05) as view:
        view.update(Progress("planned"))
        time.sleep(0.12)
        view.update(p)
        deadline = time.monotonic() + 10  # a loaded machine may draw late
        while not out.getvalue() and time.monotonic() < deadline:
            time.sleep(0.01)
        time.sleep(0.12)  # room for a second line, which must not come
    lines = out.getvalue().splitlines()
    assert lines == [progress_line(p)]  # once per new snapshot, none before the move
    assert "tick 100/461" in lines[0] and "theta -0.01000 rad (set -0.01100)" in lines[0]
