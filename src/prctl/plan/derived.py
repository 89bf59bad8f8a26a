"""Motor constants derived from a config, as the seed's tables print them (docs/design.md §6)."""

from __future__ import annotations

from dataclasses import asdict, dataclass

from prctl.config import Motor


@dataclass(frozen=True)
class Derived:
    tau_m_s: float  # mechanical time constant R J / (Kb Kt)
    tau_e_s: float | None  # electrical time constant L / R, None without L
    kd_nms_per_rad: float  # damping constant Kb Kt / R
    breakout_current_a: float  # Ts / Kt
    running_current_a: float  # Tc / Kt

    def as_dict(self) -> dict[str, float | None]:
        return asdict(self)


def derive(motor: Motor) -> Derived:
    return Derived(
        tau_m_s=motor.R * motor.J / (motor.Kb * motor.Kt),
        tau_e_s=None if motor.L is None else motor.L / motor.R,
        kd_nms_per_rad=motor.Kb * motor.Kt / motor.R,
        breakout_current_a=motor.Ts / motor.Kt,
        running_current_a=motor.Tc / motor.Kt,
    )
