"""The rig's plant: its state, advanced with the motor voltages held (docs/design.md §5)."""

from __future__ import annotations

import math

from prctl.config import RigConfig
from prctl.errors import ConfigError
from prctl.plan.planner import Pose
from prctl.plant.dynamics import Drives, Modes, State, make_dynamics
from prctl.plant.stepper import integrate

DEFAULT_STEP = 0.0006  # s, the thesis's fixed rk23 step
#: h R / L beyond which RK3 stops damping the electrical mode (its limit is about 2.5)
MAX_ELECTRICAL_STEP = 2.0
CURRENT_AT_REST = 1e-12  # A


class Plant:
    """The rig's physics: advance it with the two motor terminal voltages held.

    The step is the largest that divides the control period into whole steps no longer
    than `step` (10 ms at 0.6 ms: 17 steps of 0.588 ms). Joints are in SI (rad, m),
    motor speeds in rad/s at the shaft. `load_theta` (N m) and `load_xoa` (N) are
    external loads at the joints, resisting positive motion when positive, for faults.
    """

    def __init__(self, rig: RigConfig, start: Pose, *, step: float = DEFAULT_STEP) -> None:
        self._drives = Drives.of(rig)
        mt, mx = rig.theta.motor, rig.xoa.motor
        # with both held and no winding currents to evolve, nothing changes
        self._algebraic = mt.L is None and mx.L is None
        self.steps_per_period = math.ceil(rig.control.period / step - 1e-9)
        self.step = rig.control.period / self.steps_per_period
        for axis, motor in (("theta", mt), ("xoa", mx)):
            if motor.L is not None and self.step * motor.R / motor.L > MAX_ELECTRICAL_STEP:
                raise ConfigError(
                    f"L/R = {motor.L / motor.R * 1e3:.3g} ms is too short for the plant's "
                    f"{self.step * 1e3:.3g} ms step; omit L (the current is then algebraic) "
                    "or simulate with a smaller step",
                    key=f"{axis}.motor.L",
                    source=rig.source,
                )
        self._state: State = (start.theta, start.xoa, 0.0, 0.0, 0.0, 0.0)
        # an axis without static friction never sticks: it starts (and stays) sliding
        self._sticky = (mt.Ts > 0.0, mx.Ts > 0.0)
        self._modes: Modes = (0.0 if self._sticky[0] else 1.0, 0.0 if self._sticky[1] else 1.0)
        self._volts = (0.0, 0.0)
        self.load_theta = 0.0
        self.load_xoa = 0.0

    @property
    def theta(self) -> float:
        return self._state[0]

    @property
    def xoa(self) -> float:
        return self._state[1]

    @property
    def w_theta(self) -> float:
        return self._state[2]

    @property
    def w_xoa(self) -> float:
        return self._state[3]

    @property
    def i_theta(self) -> float:
        return self._drives.theta.current(self._volts[0], self._state[2], self._state[4])

    @property
    def i_xoa(self) -> float:
        return self._drives.xoa.current(self._volts[1], self._state[3], self._state[5])

    @property
    def at_rest(self) -> bool:
        """Both shafts held with no current or load: at 0 V nothing changes.

        A decaying winding current ends in denormals rather than at exactly 0; below
        `CURRENT_AT_REST` it holds nothing (Kt i is ~1e-11 of any break-away torque).
        """
        return (
            self._modes == (0.0, 0.0)
            and abs(self._state[4]) < CURRENT_AT_REST
            and abs(self._state[5]) < CURRENT_AT_REST
            and self.load_theta == self.load_xoa == 0.0
        )

    @property
    def stuck_theta(self) -> bool:
        return self._modes[0] == 0.0

    @property
    def stuck_xoa(self) -> bool:
        return self._modes[1] == 0.0

    def advance(self, v_theta: float, v_xoa: float, duration: float) -> None:
        """Integrate `duration` seconds (whole steps) with the terminal voltages held."""
        n = round(duration / self.step)
        if n < 0 or abs(n * self.step - duration) > 1e-9 * max(1.0, duration):
            raise ValueError(
                f"duration {duration!r} s is not a whole number of {self.step!r} s steps"
            )
        self._volts = (float(v_theta), float(v_xoa))
        loads = (self.load_theta, self.load_xoa)
        rates, release = make_dynamics(self._drives, self._volts, loads)
        self._state, self._modes = integrate(
            rates,
            release,
            (self._drives.theta.gearing, self._drives.xoa.gearing),
            self.step,
            n,
            self._state,
            self._modes,
            sticky=self._sticky,
            still_when_stuck=self._algebraic,
        )
