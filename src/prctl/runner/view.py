"""What the operator sees while the move runs (the closing summary: `records.summary`).

The loop only stores the latest `Progress` (`LiveView.update`); drawing happens in the
view's own thread (rich's refresh thread on a terminal, a once-a-second log line
otherwise), so a slow terminal never delays a tick.
"""

from __future__ import annotations

import threading
from types import TracebackType
from typing import IO, Any

from prctl.runner.progress import Progress


def _ms(seconds: Any) -> str:
    return "n/a" if seconds is None else f"{seconds * 1e3:.3f} ms"


def progress_line(p: Progress) -> str:
    return (
        f"t={p.t_s:6.2f} s {p.stage:<6} tick {p.tick + 1}/{p.ticks}  "
        f"theta {p.theta_rad:+.5f} rad (set {p.theta_sp_rad:+.5f})  "
        f"xoa {p.xoa_m:.5f} m (set {p.xoa_sp_m:.5f})  "
        f"D/A {p.ao0_v:+.3f} {p.ao1_v:+.3f} V  "
        f"late max {_ms(p.lateness_max_s)}  overruns {p.overruns}"
    )


def live_table(p: Progress) -> Any:
    """The live view as rich lays it out at any width from 80 columns: the progress bar
    takes what the fixed fields leave, each joint has its own row (measured, set point, its
    D/A command), and the loop's timing has a row of its own, so nothing is ever cut."""
    from rich.console import Group
    from rich.progress_bar import ProgressBar
    from rich.table import Table

    head = Table.grid(padding=(0, 1), expand=True)
    head.add_column(no_wrap=True)
    head.add_column(ratio=1)
    head.add_column(no_wrap=True, justify="right")
    head.add_row(
        f"{p.stage:<6}",
        ProgressBar(total=1.0, completed=p.fraction),
        f"tick {p.tick + 1}/{p.ticks}  t {p.t_s:6.2f} s",
    )
    joints = Table(box=None, padding=(0, 2), pad_edge=False)
    for name in ("joint", "measured", "set point", "D/A command"):
        joints.add_column(name, no_wrap=True, justify="left" if name == "joint" else "right")
    theta = (f"{p.theta_rad:+.5f} rad", f"{p.theta_sp_rad:+.5f} rad", f"{p.ao0_v:+.3f} V")
    xoa = (f"{p.xoa_m:.5f} m", f"{p.xoa_sp_m:.5f} m", f"{p.ao1_v:+.3f} V")
    joints.add_row("theta", *theta)
    joints.add_row("xoa", *xoa)
    timing = f"late max {_ms(p.lateness_max_s)}  overruns {p.overruns}"
    return Group(head, joints, timing)


def _warm_up() -> None:
    """Draw one frame into nothing before the loop runs: rich's first frame imports and
    builds its tables (tens of ms holding the interpreter's lock), which in the drawing
    thread would make the loop's tick late enough to abort the move."""
    import io

    from rich.console import Console
    from rich.live import Live

    console = Console(file=io.StringIO(), width=80, force_terminal=True)
    with Live(console=console, auto_refresh=False, transient=True) as live:
        live.update(live_table(Progress("move", ticks=1)), refresh=True)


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
        return live_table(p)

    def _draw(self, p: Progress) -> None:
        if not self.interactive:
            print(progress_line(p), file=self.out, flush=True)
            return
        if self._live is None:
            from rich.console import Console
            from rich.live import Live

            # transient: the view is erased when it stops (at the end, on Ctrl-C), so no
            # stale copy of it stays above the summary
            console = Console(file=self.out)
            self._live = Live(console=console, auto_refresh=False, transient=True)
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
        if self.interactive:
            _warm_up()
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
