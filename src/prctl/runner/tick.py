"""One period of the move: read the four A/D channels, check, compute, write, record."""

from __future__ import annotations

from prctl.records.buffer import SampleBuffer
from prctl.records.recording import Recording
from prctl.records.schema import PHASES, Column
from prctl.runner.context import RunContext
from prctl.runner.control import ControlLaw
from prctl.runner.dac import DacScale
from prctl.runner.loop import FixedRateLoop
from prctl.runner.progress import Progress
from prctl.runner.safety import SafetyMonitor

#: ticks between progress snapshots (0.1 s at 100 Hz)
PROGRESS_EVERY = 10


class MoveTick:
    """The loop's per-tick work; also counts clipped D/A samples."""

    def __init__(
        self, ctx: RunContext, law: ControlLaw, loop: FixedRateLoop, record: Recording
    ) -> None:
        rig = ctx.rig
        self.board = ctx.board
        self.now = ctx.clock.now
        self.law = law
        self.samples = record.samples
        self.safety = SafetyMonitor(rig, law.schedule, ctx.must_move)
        self.loop = loop
        self.progress = ctx.notify
        self.run_dir = str(record.run_dir)
        # pot volts to joints (docs/design.md §2's Kc1, Kc2 and offsets)
        self.theta_gain, self.theta_offset = rig.theta.sensor_gain, rig.theta.sensor_offset
        self.xoa_gain, self.xoa_offset = rig.xoa.sensor_gain, rig.xoa.sensor_offset
        self.dac = DacScale(rig)

    @property
    def clipped(self) -> list[int]:
        return self.dac.clipped

    def __call__(self, k: int, t: float, lateness: float) -> None:
        now = self.now
        row = self.samples.next_row()
        schedule = self.law.schedule
        theta_sp, xoa_sp = schedule.theta_sp[k], schedule.xoa_sp[k]
        row[Column.t_s] = t
        row[Column.lateness_s] = lateness
        row[Column.k] = k
        row[Column.phase] = schedule.phase(k)
        row[Column.theta_sp_rad] = theta_sp
        row[Column.xoa_sp_m] = xoa_sp
        t_read = now()
        v0, v1, v2, v3 = self.board.read_inputs()
        t_compute = now()
        theta = self.theta_gain * v1 + self.theta_offset
        xoa = self.xoa_gain * v3 + self.xoa_offset
        row[Column.ai0_v : Column.ai3_v + 1] = (v0, v1, v2, v3)
        row[Column.theta_rad] = theta
        row[Column.xoa_m] = xoa
        row[Column.read_s] = t_compute - t_read
        # From here on the tick's inputs are recorded whatever happens; outputs stay
        # NaN in the row unless the write returned.
        try:
            self.safety.check(k, t, v1, v3, theta, xoa)
            u_theta, u_xoa = self.law.command(k, theta, xoa)
            row[Column.u_theta_v] = u_theta
            row[Column.u_xoa_v] = u_xoa
            ao0 = self.dac.volts(0, u_theta)
            ao1 = self.dac.volts(1, u_xoa)
            t_write = now()
            row[Column.compute_s] = t_write - t_compute
            self.board.write_outputs(ao0, ao1)
            row[Column.write_s] = now() - t_write
            row[Column.ao0_v] = ao0
            row[Column.ao1_v] = ao1
        finally:
            self.samples.publish()
        if k % PROGRESS_EVERY == 0:
            self.progress(self.snapshot())

    def snapshot(self) -> Progress:
        """The latest published row as a `Progress`."""
        return latest_progress(
            self.samples,
            self.law.schedule.ticks,
            self.run_dir,
            self.loop.lateness_max or 0.0,
            self.loop.overruns,
        )


def latest_progress(
    samples: SampleBuffer, ticks: int, run_dir: str, lateness_max_s: float, overruns: int
) -> Progress:
    """The latest published row of `samples` as a `Progress` (either player's view)."""
    row = samples.data[samples.count - 1]
    return Progress(
        stage=PHASES[int(row[Column.phase])],
        tick=int(row[Column.k]),
        ticks=ticks,
        t_s=float(row[Column.t_s]),
        theta_rad=float(row[Column.theta_rad]),
        xoa_m=float(row[Column.xoa_m]),
        theta_sp_rad=float(row[Column.theta_sp_rad]),
        xoa_sp_m=float(row[Column.xoa_sp_m]),
        ao0_v=float(row[Column.ao0_v]),
        ao1_v=float(row[Column.ao1_v]),
        lateness_max_s=lateness_max_s,
        overruns=overruns,
        run_dir=run_dir,
    )
