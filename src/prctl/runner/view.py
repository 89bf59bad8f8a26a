"""What the operator sees: a live view while the move runs, and the closing summary.

The loop only stores the latest `Progress` (`LiveView.update`); drawing happens in the
view's own thread (rich's refresh thread on a terminal, a once-a-second log line
otherwise), so a slow terminal never delays a tick.
"""

from __future__ import annotations

import math
import threading
from types import TracebackType
from typing import IO, Any

from prctl.runner.meta import Meta
from prctl.runner.progress import Progress

#: below this fraction of its planned travel an axis is reported as stuck
STUCK_FRACTION = 0.5


def _ms(seconds: Any) -> str:
    return "n/a" if seconds is None else f"{seconds * 1e3:.3f} ms"


def _pct(value: Any) -> str:
    return "n/a (target 0)" if value is None else f"{value * 100:+.2f} %"


def progress_line(p: Progress) -> str:
    return (
        f"t={p.t_s:6.2f} s {p.stage:<6} tick {p.tick + 1}/{p.ticks}  "
        f"theta {p.theta_rad:+.5f} rad (set {p.theta_sp_rad:+.5f})  "
        f"xoa {p.xoa_m:.5f} m (set {p.xoa_sp_m:.5f})  "
        f"D/A {p.ao0_v:+.3f} {p.ao1_v:+.3f} V  "
        f"late max {_ms(p.lateness_max_s)}  overruns {p.overruns}"
    )


class LiveView:
    """A context manager drawing the latest progress from its own thread.

    Nothing is drawn before the loop's first snapshot, so a confirmation prompt can be
    answered while the view is already running. On a terminal it is a rich Live display
    refreshed 4 times a second; otherwise a plain line every `interval_s`.
    """

    def __init__(self, out: IO[str], *, interactive: bool, interval_s: float = 1.0) -> None:
        self.out = out
        self.interactive = interactive
        self.interval_s = 0.25 if interactive else interval_s
        self.latest: Progress | None = None
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="prctl-view", daemon=True)
        self._live: Any = None

    @property
    def native_id(self) -> int:
        """The drawing thread's id for the scheduler (once entered)."""
        assert self._thread.native_id is not None
        return self._thread.native_id

    def update(self, progress: Progress) -> None:
        """The move's progress callback: store only (runs on the loop's thread)."""
        self.latest = progress

    def _render(self, p: Progress) -> Any:
        from rich.console import Group
        from rich.progress_bar import ProgressBar
        from rich.text import Text

        return Group(ProgressBar(total=1.0, completed=p.fraction, width=50), Text(progress_line(p)))

    def _draw(self, p: Progress) -> None:
        if not self.interactive:
            print(progress_line(p), file=self.out, flush=True)
            return
        if self._live is None:
            from rich.console import Console
            from rich.live import Live

            self._live = Live(console=Console(file=self.out), auto_refresh=False)
            self._live.start()
        self._live.update(self._render(p), refresh=True)

    def _run(self) -> None:
        shown: Progress | None = None
        while not self._stop.wait(self.interval_s):
            p = self.latest
            if p is not None and p is not shown and p.stage in ("move", "settle"):
                self._draw(p)
                shown = p

    def __enter__(self) -> LiveView:
        self._thread.start()
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self._stop.set()
        self._thread.join()
        if self._live is not None:
            self._live.stop()


def summary_lines(meta: Meta) -> list[str]:
    """The closing summary of a run from its final `meta.json`."""
    timing = meta["timing"]
    status = meta["status"]
    head = f"{status}" + (f": {meta['reason']}" if meta.get("reason") else "")
    lines = [
        head,
        f"mode {meta['mode']}, {timing['ticks']} ticks of {timing['period_s'] * 1e3:g} ms "
        f"({timing['table_ticks']} table + {timing['settle_ticks']} settle planned)",
    ]
    final = meta.get("final")
    if final is not None:
        lines.append(
            f"final pose: theta {final['theta_rad']:+.5f} rad, xoa {final['xoa_m']:.5f} m "
            f"(mean of the last {final['samples']} samples)"
        )
        error = meta["error_pu"]
        lines.append(f"error per unit: x {_pct(error['x'])}, y {_pct(error['y'])}")
    # Only a move that ran to its end can tell a stuck axis from an interrupted one.
    reached = (meta.get("reached") or {}) if status == "completed" else {}
    for axis, fraction in reached.items():
        if fraction is not None and math.isfinite(fraction) and fraction < STUCK_FRACTION:
            lines.append(
                f"warning: {axis} covered only {fraction * 100:.0f} % of its planned travel: "
                "the axis stuck (SPEC.md §5); --mode pid corrects this"
            )
    lines.append(
        f"lateness p50 {_ms(timing.get('lateness_p50_s'))}, p99 "
        f"{_ms(timing.get('lateness_p99_s'))}, max {_ms(timing.get('lateness_max_s'))}; "
        f"{timing.get('overruns', 0)} overruns, {timing.get('skipped_periods', 0)} skipped periods"
    )
    lines.append(
        f"I/O p99: read {_ms(timing.get('read_p99_s'))}, compute "
        f"{_ms(timing.get('compute_p99_s'))}, write {_ms(timing.get('write_p99_s'))}; "
        f"{meta['clipped_samples']['total']} D/A samples clipped"
    )
    rt = meta.get("rt") or {}
    if rt.get("requested_priority") is not None:
        got = f"{rt['sched_policy']} {rt['sched_priority']}"
        if rt.get("sched_error"):
            got += f" (SCHED_FIFO refused: {rt['sched_error']})"
        lock = "mlockall" if rt.get("mlockall") else f"no mlockall ({rt.get('mlockall_error')})"
        lines.append(f"real-time: {got}, {lock}")
    zeroed = "yes" if meta["outputs_zeroed"] else "NO: check the amplifier's enable"
    lines.append(f"outputs zeroed: {zeroed}")
    lines.extend(f"problem: {problem}" for problem in meta.get("problems", []))
    return lines
