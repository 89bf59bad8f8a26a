"""The closing summary of a run, read from its final `meta.json`.

`prctl run` prints it at the end and the service sends it with a move's outcome, so a
client ends with the same lines whether it ran the move or followed it.
"""

from __future__ import annotations

import math
from typing import Any

from prctl.records.schema import (
    Meta,
    PacingMeta,
    PlannedMeta,
    RunStatus,
    StartMeta,
    missing_as_none,
)
from prctl.units import shown_length, typed_length_unit

#: how to obtain real time when the kernel refused it, appended to the summary's line
GRANT_RT = (
    "to grant it, install systemd/limits.d/prctl.conf and join group prctl "
    "(systemd/README.md), or pass --no-rt"
)
#: below this fraction of its planned travel an axis is reported as stuck
STUCK_FRACTION = 0.5


def _ms(seconds: Any) -> str:
    return "n/a" if seconds is None else f"{seconds * 1e3:.3f} ms"


def _counts(value: Any) -> str:
    return "n/a" if value is None else f"{value:+.1f}"


def _pct(value: Any) -> str:
    return "n/a (target 0)" if value is None else f"{value * 100:+.2f} %"


def board_kind(url: str) -> str:
    """What a board URL drives, as a prompt or summary names it: a simulation stands apart
    from real hardware, which moves a rig."""
    from prctl.boards.registry import capabilities

    return "simulated" if capabilities(url).simulated else "REAL HARDWARE"


def plan_lines(start: StartMeta, planned: PlannedMeta, mode: str, unit: str) -> list[str]:
    """The `start:`, `planned:` and `table:` lines shown before a move (by `run` and `move`)."""
    clipped = planned["table_clipped"]
    return [
        f"start: theta {start['theta_rad']:+.5f} rad, xoa {shown_length(start['xoa_m'], unit)} "
        f"(mean of {start['samples']} samples)",
        f"planned: theta {planned['theta_rad']:+.5f} rad, xoa "
        f"{shown_length(planned['xoa_m'], unit)} in {planned['move_time_s']:.2f} s",
        f"table: {planned['table_ticks']} ticks, {clipped['theta'] + clipped['xoa']} D/A "
        f"samples clipped, mode {mode}",
    ]


def pacing_line(pacing: PacingMeta) -> str:
    """Who kept the time and why; board-paced, the rate set and how late the polls were."""
    line = f"pacing: {pacing['used']} ({pacing['requested']}: {pacing['why']})"
    rate = missing_as_none(lambda: pacing["rate_hz"])
    if rate is not None:
        late = [
            missing_as_none(lambda: pacing["poll_lateness_p50_s"]),
            missing_as_none(lambda: pacing["poll_lateness_p99_s"]),
            missing_as_none(lambda: pacing["poll_lateness_max_s"]),
        ]
        line += (
            f", {rate:g} Hz set; polls late p50 {_ms(late[0])}, p99 {_ms(late[1])}, "
            f"max {_ms(late[2])}"
        )
    return line


def summary_lines(meta: Meta) -> list[str]:
    """The closing summary of a run from its final `meta.json`."""
    timing = meta["timing"]
    status = meta["status"]
    head = f"{status}" + (f": {meta['reason']}" if missing_as_none(lambda: meta["reason"]) else "")
    unit = typed_length_unit(missing_as_none(lambda: meta["target"]["x"]))
    board = missing_as_none(lambda: meta["board"])
    lines = [head] if board is None else [head, f"board {board} ({board_kind(board)})"]
    lines += [
        f"mode {meta['mode']}, {timing['ticks']} ticks of {timing['period_s'] * 1e3:g} ms "
        f"({timing['table_ticks']} table + {timing['settle_ticks']} settle planned)",
    ]
    pacing = missing_as_none(lambda: meta["pacing"])
    if pacing is not None:
        lines.append(pacing_line(pacing))
    final = missing_as_none(lambda: meta["final"])
    if final is not None:
        lines.append(
            f"final pose: theta {final['theta_rad']:+.5f} rad, "
            f"xoa {shown_length(final['xoa_m'], unit)} "
            f"(mean of the last {final['samples']} samples)"
        )
        reached_x = missing_as_none(lambda: final["picture_x_m"])
        if reached_x is not None:
            lines.append(
                f"picture point reached: x {shown_length(reached_x, unit)}, "
                f"y {shown_length(final['picture_y_m'], unit)}"
            )
        error = meta["error_pu"]
        lines.append(
            f"error per unit (target − reached, over the target): x {_pct(error['x'])}, "
            f"y {_pct(error['y'])}"
        )
        counts = missing_as_none(lambda: meta["error_counts"])
        if counts is not None:
            lines.append(
                f"error in A/D counts: theta {_counts(counts['theta'])}, "
                f"xoa {_counts(counts['xoa'])}"
            )
    settle = missing_as_none(lambda: meta["settle"])
    if settle is not None and settle["ended"] is not None:
        tol = settle["tolerance"]
        within = (
            f"theta within {tol['theta_rad'] * 1e3:.3g} mrad, "
            f"xoa within {tol['xoa_m'] * 1e6:.3g} µm"
        )
        if settle["ended"] == "landed":
            lines.append(f"settle: landed after {settle['time_s']:.2f} s ({within})")
        else:
            lines.append(f"settle: time limit of {settle['time_s']:.2f} s reached before {within}")
    # Only a move that ran to its end can tell a stuck axis from an interrupted one.
    reached = missing_as_none(lambda: meta["reached"]) if status is RunStatus.COMPLETED else None
    covered = [] if reached is None else [("theta", reached["theta"]), ("xoa", reached["xoa"])]
    for axis, fraction in covered:
        if fraction is not None and math.isfinite(fraction) and fraction < STUCK_FRACTION:
            lines.append(
                f"warning: {axis} covered only {fraction * 100:.0f} % of its planned travel: "
                "the axis stuck (docs/design.md §5); --mode pid corrects this"
            )
    late = [
        missing_as_none(lambda: timing["lateness_p50_s"]),
        missing_as_none(lambda: timing["lateness_p99_s"]),
        missing_as_none(lambda: timing["lateness_max_s"]),
    ]
    overruns = missing_as_none(lambda: timing["overruns"]) or 0
    skipped = missing_as_none(lambda: timing["skipped_periods"]) or 0
    lines.append(
        f"lateness p50 {_ms(late[0])}, p99 {_ms(late[1])}, max {_ms(late[2])}; "
        f"{overruns} overruns, {skipped} skipped periods"
    )
    read, compute = (
        missing_as_none(lambda: timing["read_p99_s"]),
        missing_as_none(lambda: timing["compute_p99_s"]),
    )
    write = missing_as_none(lambda: timing["write_p99_s"])
    lines.append(
        f"I/O p99: read {_ms(read)}, compute {_ms(compute)}, write {_ms(write)}; "
        f"{meta['clipped_samples']['total']} D/A samples clipped"
    )
    link = missing_as_none(lambda: meta["board_counts"]) or {}
    if link.get("late_replies"):
        lines.append(
            f"link: {link['late_replies']} requests sent again after a late reply (a busy "
            "machine or a noisy line; see each tick's read_s and write_s in samples.csv)"
        )
    rt = missing_as_none(lambda: meta["rt"]) or {}
    if rt.get("requested_priority") is not None:
        got = f"{rt['sched_policy']} {rt['sched_priority']}"
        if rt.get("sched_error"):
            got += f" (SCHED_FIFO refused: {rt['sched_error']})"
        lock = "mlockall" if rt.get("mlockall") else f"no mlockall ({rt.get('mlockall_error')})"
        refused = rt.get("sched_error") or not rt.get("mlockall")
        lines.append(f"real-time: {got}, {lock}" + (f"; {GRANT_RT}" if refused else ""))
    zeroed = "yes" if meta["outputs_zeroed"] else "NO: check the amplifier's enable"
    lines.append(f"outputs zeroed: {zeroed}")
    lines.extend(
        f"problem: {problem}" for problem in missing_as_none(lambda: meta["problems"]) or []
    )
    return lines
