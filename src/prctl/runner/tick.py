"""One period of the move: read the four A/D channels, check, compute, write, record."""

from __future__ import annotations

from prctl.boards.base import Board
from prctl.clock import Clock
from prctl.config import RigConfig
from prctl.records import buffer as col
from prctl.records.buffer import SampleBuffer
from prctl.records.schema import PHASES
from prctl.runner.control import ControlLaw
from prctl.runner.loop import FixedRateLoop
from prctl.runner.progress import Progress, ProgressCallback
from prctl.runner.safety import SafetyMonitor

#: ticks between progress snapshots (0.1 s at 100 Hz)
PROGRESS_EVERY = 10


class MoveTick:
    """The loop's per-tick work; also counts clipped D/A samples."""

    def __init__(
        self,
        rig: RigConfig,
        board: Board,
        clock: Clock,
        law: ControlLaw,
        samples: SampleBuffer,
        safety: SafetyMonitor,
        loop: FixedRateLoop,
        progress: ProgressCallback | None,
        run_dir: str,
    ) -> None:
        self.board = board
        self.now = clock.now
        self.law = law
        self.samples = samples
        self.safety = safety
        self.loop = loop
        self.progress = progress
        self.run_dir = run_dir
        self.kc1, self.off1 = rig.theta.sensor_gain, rig.theta.sensor_offset
        self.kc2, self.off2 = rig.xoa.sensor_gain, rig.xoa.sensor_offset
        self.amp = rig.daq.amp_gain
        self.ao_low, self.ao_high = rig.daq.ao_range
        self.clipped = [0, 0]

    def _dac(self, axis: int, u: float) -> float:
        volts = u / self.amp
        if volts > self.ao_high:
            self.clipped[axis] += 1
            return self.ao_high
        if volts < self.ao_low:
            self.clipped[axis] += 1
            return self.ao_low
        return volts

    def __call__(self, k: int, t: float, lateness: float) -> None:
        now = self.now
        row = self.samples.next_row()
        schedule = self.law.schedule
        theta_sp, xoa_sp = schedule.theta_sp[k], schedule.xoa_sp[k]
        row[col.T] = t
        row[col.LATENESS] = lateness
        row[col.K] = k
        row[col.PHASE] = schedule.phase(k)
        row[col.THETA_SP] = theta_sp
        row[col.XOA_SP] = xoa_sp
        t_read = now()
        v0, v1, v2, v3 = self.board.read_inputs()
        t_compute = now()
        theta = self.kc1 * v1 + self.off1
        xoa = self.kc2 * v3 + self.off2
        row[col.AI0 : col.AI3 + 1] = (v0, v1, v2, v3)
        row[col.THETA] = theta
        row[col.XOA] = xoa
        row[col.READ] = t_compute - t_read
        # From here on the tick's inputs are recorded whatever happens; outputs stay
        # NaN in the row unless the write returned.
        try:
            self.safety.check(k, t, v1, v3, theta, xoa)
            u_theta, u_xoa = self.law.command(k, theta, xoa)
            row[col.U_THETA] = u_theta
            row[col.U_XOA] = u_xoa
            ao0 = self._dac(0, u_theta)
            ao1 = self._dac(1, u_xoa)
            t_write = now()
            row[col.COMPUTE] = t_write - t_compute
            self.board.write_outputs(ao0, ao1)
            row[col.WRITE] = now() - t_write
            row[col.AO0] = ao0
            row[col.AO1] = ao1
        finally:
            self.samples.publish()
        if self.progress is not None and k % PROGRESS_EVERY == 0:
            self.progress(self.snapshot())

    def snapshot(self) -> Progress:
        """The latest published row as a `Progress`."""
        row = self.samples.data[self.samples.count - 1]
        return Progress(
            stage=PHASES[int(row[col.PHASE])],
            tick=int(row[col.K]),
            ticks=self.law.schedule.ticks,
            t_s=float(row[col.T]),
            theta_rad=float(row[col.THETA]),
            xoa_m=float(row[col.XOA]),
            theta_sp_rad=float(row[col.THETA_SP]),
            xoa_sp_m=float(row[col.XOA_SP]),
            ao0_v=float(row[col.AO0]),
            ao1_v=float(row[col.AO1]),
            lateness_max_s=self.loop.lateness_max or 0.0,
            overruns=self.loop.overruns,
            run_dir=self.run_dir,
        )
