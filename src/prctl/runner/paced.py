"""The board-paced player: the board plays the whole table on its clock, the host watches.

The second player of a table, beside the fixed-rate loop (`loop`, `tick`): the table,
its settle (0 V in feedforward) and a 0 V tail are uploaded at once, so that a board
left alone (a host that died mid-move) ends at 0 V. The host then polls about every
`POLL_S` for the A/D rows the board recorded, and runs each through the same safety
checks as a tick (`SafetyMonitor`): a trip, an abort request or a signal stops the
scan and drives 0 V within one poll. Each row is one period on the board's clock, so
the record is complete whatever the host did meanwhile: a late poll is no overrun,
only a wait, and how late the polls were is recorded apart (`PacingMeta`). The one
fault of time left is the board's own: no new rows for `control.max_gap` means the
board or its link stopped.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from prctl.boards.paced import PacedPlayback, PacedRows
from prctl.errors import BoardError
from prctl.records.recording import Recording
from prctl.records.schema import Column, PacingMeta
from prctl.runner.context import RunContext
from prctl.runner.control import ControlLaw
from prctl.runner.dac import DacScale
from prctl.runner.ending import Ending, Played
from prctl.runner.rt import RtReport
from prctl.runner.safety import SafetyMonitor
from prctl.runner.stats import percentiles
from prctl.runner.tick import PROGRESS_EVERY, latest_progress

#: how often the host asks the board for its new rows (s)
POLL_S = 0.01
#: 0 V samples played after the table and its settle, whatever the host does
TAIL_SAMPLES = 1


class BoardPacedPlayer:
    """Plays `ctx`'s table on the board's clock into `record` (see the module's docstring)."""

    def __init__(self, ctx: RunContext, law: ControlLaw, record: Recording) -> None:
        rig = ctx.rig
        self.ctx = ctx
        self.law = law
        self.samples = record.samples
        self.run_dir = str(record.run_dir)
        self.safety = SafetyMonitor(rig, law.schedule, ctx.must_move)
        self.dac = DacScale(rig)
        self.theta_gain, self.theta_offset = rig.theta.sensor_gain, rig.theta.sensor_offset
        self.xoa_gain, self.xoa_offset = rig.xoa.sensor_gain, rig.xoa.sensor_offset
        self.period = rig.control.period
        self.rate_hz: float | None = None
        #: the board's sample period, from the rate it set
        self.sample_s = self.period
        self.poll_lateness: list[float] = []
        #: the latest poll so far, for the live view
        self.poll_late_max = 0.0
        #: the next sample index a poll must return
        self.next_index = 0

    def table_volts(self) -> NDArray[np.float64]:
        """The D/A volts of every period (table, settle), then the 0 V tail."""
        schedule = self.law.schedule
        limits = DacScale(self.ctx.rig)  # counts nothing: the rows count what was played
        volts = [
            (limits.volts(0, schedule.u_theta[k]), limits.volts(1, schedule.u_xoa[k]))
            for k in range(schedule.ticks)
        ]
        volts += [(0.0, 0.0)] * TAIL_SAMPLES
        return np.array(volts, dtype=np.float64)

    def play(self, ending: Ending) -> None:
        """Upload and play the table, polling until the board has played all of it, an
        abort request came or a check tripped (raised); the scan is stopped on every way
        out (a failure to stop is left to the run's zeroing, which retries)."""
        ctx = self.ctx
        playback = ctx.board.start_paced(self.table_volts(), self.period)
        self.rate_hz = playback.rate_hz
        self.sample_s = 1.0 / playback.rate_hz
        try:
            self._poll_until_done(playback, ending)
        finally:
            try:
                playback.stop()
            except BoardError as exc:
                ending.problems.append(f"stopping the board's playback failed: {exc}")

    def _poll_until_done(self, playback: PacedPlayback, ending: Ending) -> None:
        clock, abort = self.ctx.clock, self.ctx.abort
        max_gap = self.ctx.rig.control.max_gap
        deadline = last_rows_at = clock.now()
        while not playback.finished:
            if abort.is_set():
                ending.abort_requested(abort)
                return
            deadline += POLL_S
            clock.sleep_until(deadline)
            woke = clock.now()
            self.poll_lateness.append(woke - deadline)
            self.poll_late_max = max(self.poll_late_max, woke - deadline)
            # After a stall the next poll is due a period from now, not in a burst.
            deadline = max(deadline, woke - POLL_S)
            rows = playback.poll()
            if len(rows):
                last_rows_at = woke
                self._take(rows)
            elif woke - last_rows_at > max_gap:
                raise BoardError(
                    f"no A/D rows from the board for {(woke - last_rows_at) * 1e3:.1f} ms "
                    f"(sample {self.next_index} of {self.law.schedule.ticks}), more than "
                    f"control.max_gap {max_gap * 1e3:g} ms: the board or its link stopped"
                )

    def _take(self, rows: PacedRows) -> None:
        """Record and check each row (a trip raises after its row is recorded)."""
        if rows.first_index != self.next_index:
            raise BoardError(
                f"the board skipped samples {self.next_index} to {rows.first_index - 1}"
            )
        self.next_index += len(rows)
        schedule = self.law.schedule
        for j in range(len(rows)):
            k = rows.first_index + j
            if k >= schedule.ticks:
                continue  # the 0 V tail: no period of the run
            self._row(k, k * self.sample_s, rows.inputs[j], rows.outputs[j])
            if k % PROGRESS_EVERY == 0:
                late = self.poll_late_max
                self.ctx.notify(
                    latest_progress(self.samples, schedule.ticks, self.run_dir, late, 0)
                )

    def _row(
        self, k: int, t: float, inputs: NDArray[np.float64], outputs: NDArray[np.float64]
    ) -> None:
        schedule = self.law.schedule
        row = self.samples.next_row()
        v0, v1, v2, v3 = (float(v) for v in inputs)
        theta = self.theta_gain * v1 + self.theta_offset
        xoa = self.xoa_gain * v3 + self.xoa_offset
        # on the board's clock every sample is on time; the host's lateness is the polls'
        row[Column.t_s] = t
        row[Column.lateness_s] = 0.0
        row[Column.k] = k
        row[Column.phase] = schedule.phase(k)
        row[Column.theta_sp_rad] = schedule.theta_sp[k]
        row[Column.xoa_sp_m] = schedule.xoa_sp[k]
        row[Column.ai0_v : Column.ai3_v + 1] = (v0, v1, v2, v3)
        row[Column.theta_rad] = theta
        row[Column.xoa_m] = xoa
        # the board played these whatever the checks say: they are recorded first
        u_theta, u_xoa = self.law.command(k, theta, xoa)
        row[Column.u_theta_v] = u_theta
        row[Column.u_xoa_v] = u_xoa
        self.dac.volts(0, u_theta)
        self.dac.volts(1, u_xoa)
        row[Column.ao0_v] = float(outputs[0])
        row[Column.ao1_v] = float(outputs[1])
        try:
            self.safety.check(k, t, v1, v3, theta, xoa)
        finally:
            self.samples.publish()

    def played(self, rt: RtReport) -> Played:
        """No overruns (the board kept the time); the pacing with the polls' lateness."""
        clipped = self.dac.clipped
        return Played(0, 0, None, (clipped[0], clipped[1]), rt, self.pacing_meta())

    def pacing_meta(self) -> PacingMeta:
        """The choice with the rate the board set and the polls' lateness."""
        assert self.ctx.pacing is not None
        base = self.ctx.pacing.as_meta()
        p50, p99, peak = percentiles(np.array(self.poll_lateness, dtype=np.float64))
        meta: PacingMeta = {**base, "poll_period_s": POLL_S, "polls": len(self.poll_lateness)}
        if self.rate_hz is not None:
            meta["rate_hz"] = self.rate_hz
        meta["poll_lateness_p50_s"] = p50
        meta["poll_lateness_p99_s"] = p99
        meta["poll_lateness_max_s"] = peak
        return meta
