"""The closing summary of a run, as `prctl run` prints it and the service sends it."""

from __future__ import annotations

from typing import Any

from prctl.records.schema import Meta, meta_from_json
from prctl.records.summary import summary_lines


def meta(**changes: Any) -> Meta:
    base: dict[str, Any] = {
        "status": "completed",
        "reason": "",
        "mode": "feedforward",
        "board": "sim://",
        "target": {"x_m": 3.5e-3, "y_m": 0.0, "x": "3.5 mm", "y": "0 mm"},
        "final": {
            "theta_rad": -0.0777,
            "xoa_m": 0.0851,
            "samples": 10,
            "picture_x_m": 3.457e-3,
            "picture_y_m": 1e-5,
        },
        "error_pu": {"x": 0.0123, "y": None},
        "reached": {"theta": 0.98, "xoa": 1.01},
        "timing": {
            "period_s": 0.01,
            "ticks": 461,
            "table_ticks": 361,
            "settle_ticks": 100,
            "lateness_p50_s": 2e-5,
            "lateness_p99_s": 1.5e-4,
            "lateness_max_s": 9e-4,
            "overruns": 0,
            "skipped_periods": 0,
            "read_p99_s": 1e-5,
            "compute_p99_s": 2e-5,
            "write_p99_s": 3e-5,
        },
        "clipped_samples": {"theta": 0, "xoa": 2, "total": 2},
        "outputs_zeroed": True,
        "problems": [],
    }
    return meta_from_json(base | changes, required=())


def test_summary_of_a_completed_move() -> None:
    text = "\n".join(summary_lines(meta()))
    assert text.startswith("completed\nboard sim:// (simulated)\n")
    # lengths in the unit the target was typed in (mm)
    assert "final pose: theta -0.07770 rad, xoa 85.100 mm (mean of the last 10 samples)" in text
    assert "picture point reached: x 3.457 mm, y 0.010 mm" in text
    assert "error per unit (target − reached, over the target): x +1.23 %, y n/a (target 0)" in text
    assert "lateness p50 0.020 ms, p99 0.150 ms, max 0.900 ms; 0 overruns" in text
    assert "2 D/A samples clipped" in text
    assert "outputs zeroed: yes" in text
    assert "warning" not in text
    assert "real-time" not in text  # none was asked for
    assert "link:" not in text  # a board with nothing to count


def test_summary_says_how_many_requests_a_late_link_made_again() -> None:
    quiet = summary_lines(meta(board_counts={"late_replies": 0, "rx_discarded": 0}))
    assert not any(line.startswith("link:") for line in quiet)
    lines = summary_lines(meta(board_counts={"late_replies": 12, "rx_discarded": 0}))
    link = [line for line in lines if line.startswith("link:")]
    assert link == [
        "link: 12 requests sent again after a late reply (a busy machine or a noisy line; "
        "see each tick's read_s and write_s in samples.csv)"
    ]


def test_summary_says_what_real_time_settings_were_refused() -> None:
    rt = {"requested_priority": 50, "sched_policy": "SCHED_OTHER", "sched_priority": 0}
    rt |= {"sched_error": "EPERM: Operation not permitted", "mlockall": False}
    rt |= {"mlockall_error": "ENOMEM: Cannot allocate memory"}
    text = "\n".join(summary_lines(meta(rt=rt)))
    assert (
        "real-time: SCHED_OTHER 0 (SCHED_FIFO refused: EPERM: Operation not permitted), "
        "no mlockall (ENOMEM: Cannot allocate memory); to grant it, install "
        "systemd/limits.d/prctl.conf and join group prctl (systemd/README.md), or pass --no-rt"
    ) in text


def test_summary_of_real_time_obtained_has_no_hint() -> None:
    rt = {"requested_priority": 40, "sched_policy": "SCHED_FIFO", "sched_priority": 40}
    rt |= {"sched_error": None, "mlockall": True, "mlockall_error": None}
    lines = summary_lines(meta(rt=rt))
    assert "real-time: SCHED_FIFO 40, mlockall" in lines


def test_summary_names_the_reason_a_stuck_axis_and_live_outputs() -> None:
    lines = summary_lines(
        meta(
            status="failed",
            reason="board error: injected",
            reached={"theta": 0.03, "xoa": 1.0},
            outputs_zeroed=False,
            problems=["the outputs could not be zeroed: gone"],
            final=None,
        )
    )
    text = "\n".join(lines)
    assert lines[0] == "failed: board error: injected"
    assert "covered only" not in text  # an interrupted move is not a stuck axis
    assert "outputs zeroed: NO" in text
    assert "problem: the outputs could not be zeroed: gone" in text
    assert "final pose" not in text


def test_a_completed_move_with_a_stuck_axis_says_so() -> None:
    text = "\n".join(summary_lines(meta(reached={"theta": 0.03, "xoa": 1.0})))
    assert "warning: theta covered only 3 % of its planned travel" in text
    assert "xoa covered" not in text


def test_summary_lengths_are_in_inches_beside_si_when_typed_bare() -> None:
    target = {"x_m": 3.5e-3, "y_m": 3.5e-3, "x": "0.1378", "y": "0.1378"}
    text = "\n".join(summary_lines(meta(target=target, board="uldaq://")))
    assert "board uldaq:// (REAL HARDWARE)" in text
    assert "xoa 3.3504 in (85.100 mm)" in text
    assert "picture point reached: x 0.1361 in (3.457 mm), y 0.0004 in (0.010 mm)" in text


def test_summary_gives_the_error_in_counts_and_how_the_settle_ended() -> None:
    tolerance = {"theta_rad": 5.6e-4, "xoa_m": 4.06e-6}
    landed = summary_lines(
        meta(
            mode="pid",
            error_counts={"theta": 0.4, "xoa": -1.26},
            settle={"ended": "landed", "time_s": 0.31, "tolerance": tolerance},
        )
    )
    assert "error in A/D counts: theta +0.4, xoa -1.3" in landed
    assert "settle: landed after 0.31 s (theta within 0.56 mrad, xoa within 4.06 µm)" in landed
    timed_out = summary_lines(
        meta(mode="pid", settle={"ended": "time_limit", "time_s": 1.0, "tolerance": tolerance})
    )
    assert any(line.startswith("settle: time limit of 1.00 s reached") for line in timed_out)
    plain = summary_lines(meta())
    assert not any(line.startswith("settle:") or "A/D counts" in line for line in plain)
