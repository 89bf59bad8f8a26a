"""The readable form of `check-config`: the rig's values and its derived constants."""

from __future__ import annotations

from rich.console import Console
from rich.table import Table

from prctl.config import Motor, RigConfig
from prctl.plan.derived import Derived
from prctl.units import from_si

#: motor fields: (SI unit shown, the thesis's unit)
MOTOR_UNITS: dict[str, tuple[str, str]] = {
    "J": ("kg*m**2", "ozf*in*s**2"),
    "R": ("ohm", "ohm"),
    "L": ("H", "H"),
    "Kt": ("N*m/A", "ozf*in/A"),
    "Kb": ("V*s/rad", "V*s/rad"),
    "D": ("N*m*s/rad", "ozf*in*s/rad"),
    "Tc": ("N*m", "ozf*in"),
    "Ts": ("N*m", "ozf*in"),
    "gear_ratio": ("", ""),
    "radius": ("m", "in"),
    "stribeck_velocity": ("rad/s", "rad/s"),
    "supply": ("V", "V"),
    "peak_current": ("A", "A"),
}


def _si(value: float, unit: str) -> str:
    """An SI value to 5 significant digits: the configs give 4 to 6 in the thesis's units,
    so a 6th digit in SI is the conversion's noise (`0.0449999 m` for 1.77165 in)."""
    return f"{value:.5g} {unit}".rstrip()


def _both(value: float, si: str, thesis: str) -> str:
    """The SI value, then the thesis's unit's, unless it is the same unit (`23.25 ohm`)."""
    if si == thesis:
        return _si(value, si)
    return f"{_si(value, si)}  ({from_si(value, thesis):.6g} {thesis})"


def _motor_rows(table: Table, theta: Motor, xoa: Motor) -> None:
    for field, (si, thesis) in MOTOR_UNITS.items():
        cells = []
        for motor in (theta, xoa):
            value = getattr(motor, field)
            if value is None:
                cells.append("–")
            elif thesis:
                cells.append(_both(value, si, thesis))
            else:
                cells.append(f"{value:.6g}")
        table.add_row(field, *cells)


def _derived_rows(table: Table, theta: Derived, xoa: Derived) -> None:
    def ms(v: float | None) -> str:
        return "–" if v is None else f"{v * 1e3:.4g} ms"

    def kd(v: float) -> str:
        return f"{v:.5g} N*m*s/rad ({from_si(v, 'ozf*in*s/rad'):.5g} ozf*in*s/rad)"

    rows = (
        ("tau_m = R J/(Kb Kt)", ms(theta.tau_m_s), ms(xoa.tau_m_s)),
        ("tau_e = L/R", ms(theta.tau_e_s), ms(xoa.tau_e_s)),
        ("KD = Kb Kt/R", kd(theta.kd_nms_per_rad), kd(xoa.kd_nms_per_rad)),
        (
            "break-out current Ts/Kt",
            f"{theta.breakout_current_a:.4g} A",
            f"{xoa.breakout_current_a:.4g} A",
        ),
        (
            "running current Tc/Kt",
            f"{theta.running_current_a:.4g} A",
            f"{xoa.running_current_a:.4g} A",
        ),
    )
    for row in rows:
        table.add_row(*row)


def show_config(rig: RigConfig, derived: dict[str, Derived]) -> None:
    console = Console()
    console.print(f"[bold]{rig.name}[/bold]: {rig.description}  ({rig.source})")
    g = rig.geometry
    geo = Table(title="geometry", show_header=False)
    for field, unit, thesis in (
        ("l1", "m", "in"),
        ("l2", "m", "in"),
        ("x_camera", "m", "in"),
        ("xoa_home", "m", "in"),
        ("m1", "kg", "ozf*s**2/in"),
        ("m2", "kg", "ozf*s**2/in"),
        ("m3", "kg", "ozf*s**2/in"),
        ("izz2", "kg*m**2", "ozf*in*s**2"),
    ):
        value = getattr(g, field)
        geo.add_row(field, _si(value, unit), f"{from_si(value, thesis):.6g} {thesis}")
    console.print(geo)
    motors = Table(title="motors")
    motors.add_column("")
    motors.add_column("theta")
    motors.add_column("xoa")
    _motor_rows(motors, rig.theta.motor, rig.xoa.motor)
    motors.add_section()
    _derived_rows(motors, derived["theta"], derived["xoa"])
    console.print(motors)
    c, d = rig.control, rig.daq
    console.print(
        f"control: period {c.period * 1e3:g} ms, move time {c.move_time:g} s, stiction pulse "
        f"{c.stiction_ticks} ticks, start average {c.start_samples} samples, settle "
        f"{c.settle_time:g} s, derivatives {c.derivatives}\n"
        f"daq: A/D {d.ai_range[0]:+g}..{d.ai_range[1]:+g} V {d.ai_bits}-bit {d.input_mode} "
        f"channels {list(d.channels.ai)}, D/A {d.ao_range[0]:+g}..{d.ao_range[1]:+g} V "
        f"{d.ao_bits}-bit channels {list(d.channels.ao)}, amplifier gain {d.amp_gain:g}\n"
        f"travel: theta {rig.theta.travel[0]:+.4g}..{rig.theta.travel[1]:+.4g} rad, xoa "
        f"{rig.xoa.travel[0]:.4g}..{rig.xoa.travel[1]:.4g} m; default board {rig.board}"
    )
