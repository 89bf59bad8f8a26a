"""A move's progress through strict JSON, as the service sends it to its clients."""

from __future__ import annotations

import json
import math

from prctl.runner.progress import Progress, progress_fields, progress_from_fields


def test_progress_survives_strict_json() -> None:
    start = Progress("start")  # joints and outputs still NaN
    line = json.dumps(progress_fields(start), allow_nan=False)  # would raise on NaN
    back = progress_from_fields(json.loads(line))
    assert back.stage == "start" and math.isnan(back.theta_rad) and math.isnan(back.ao1_v)
    moving = Progress("move", 5, 10, 0.05, 0.1, 0.08, 0.1, 0.08, 1.5, -0.5, 1e-5, 0, run_dir="/r")
    assert progress_from_fields(progress_fields(moving) | {"later": 1}) == moving
