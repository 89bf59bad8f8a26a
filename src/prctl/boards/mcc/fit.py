"""Whether an MCC device can run a rig: channels, input mode and ranges (docs/design.md §10).

Decided on plain data (`DeviceCaps`, read from the device's info without connecting),
so `prctl boards` can say why a device does not fit before anyone tries to open it.
uldaq ranges are handled by name (`BIP5VOLTS`, `BIP2PT5VOLTS`, `UNI5VOLTS` ...).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import TYPE_CHECKING

from prctl.errors import BoardOpenError

if TYPE_CHECKING:
    from prctl.config import RigConfig

#: Boards whose outputs are bipolar and whose inputs have ±5 V single-ended (docs/design.md §10).
BOARDS_THAT_FIT = "USB-1208HS-2AO, USB-1608GX-2AO, USB-1608HS-2AO, USB-1808"

_RANGE = re.compile(r"(BIP|UNI)(\d*)(?:PT(\d+))?VOLTS")


@dataclass(frozen=True)
class DeviceCaps:
    """What a device offers, by uldaq names; input modes as the rig config spells them."""

    product: str
    serial: str
    ai_channels: dict[str, int]  # by input mode: "single-ended", "differential"
    ai_ranges: dict[str, tuple[str, ...]]
    ai_bits: int
    ao_channels: int
    ao_ranges: tuple[str, ...]
    ao_bits: int


def range_volts(name: str) -> tuple[float, float] | None:
    """The volts of a uldaq range name, e.g. BIP2PT5VOLTS -> (-2.5, 2.5); None for others."""
    match = _RANGE.fullmatch(name)
    if match is None:
        return None
    kind, whole, fraction = match.groups()
    span = float(f"{whole or '0'}.{fraction or '0'}")
    return (-span, span) if kind == "BIP" else (0.0, span)


def _volts(volt_range: tuple[float, float]) -> str:
    return f"{volt_range[0]:+g}..{volt_range[1]:+g} V"


def _same(a: tuple[float, float], b: tuple[float, float]) -> bool:
    return abs(a[0] - b[0]) < 1e-9 and abs(a[1] - b[1]) < 1e-9


def input_range(caps: DeviceCaps, rig: RigConfig) -> str | None:
    """The device's A/D range equal to the rig's (the pots are scaled for it), if any."""
    ranges = caps.ai_ranges.get(rig.daq.input_mode, ())
    volts = {name: range_volts(name) for name in ranges}
    return next((n for n, v in volts.items() if v and _same(v, rig.daq.ai_range)), None)


def output_range(caps: DeviceCaps, rig: RigConfig) -> str | None:
    """The narrowest D/A range holding the rig's D/A range (BIP10VOLTS for ±5 V in practice)."""
    low, high = rig.daq.ao_range
    holding = [
        (v[1] - v[0], name)
        for name in caps.ao_ranges
        if (v := range_volts(name)) and v[0] <= low and high <= v[1]
    ]
    return min(holding)[1] if holding else None


def fit_problems(caps: DeviceCaps, rig: RigConfig) -> list[str]:
    """Why this device cannot run `rig`, one phrase per problem; empty when it fits."""
    daq = rig.daq
    mode = daq.input_mode
    problems = []
    have_ai = caps.ai_channels.get(mode, 0)
    if max(daq.channels.ai) >= have_ai:
        problems.append(
            f"it has {have_ai} {mode} A/D channels and the rig reads channels "
            f"{list(daq.channels.ai)} (daq.channels.ai)"
        )
    elif input_range(caps, rig) is None:
        offered = ", ".join(caps.ai_ranges.get(mode, ())) or "none"
        problems.append(
            f"its A/D has no {_volts(daq.ai_range)} range in {mode} mode (daq.ai_range; "
            f"it offers {offered})"
        )
    if daq.channels.ao[0] == daq.channels.ao[1]:
        problems.append(f"daq.channels.ao names D/A channel {daq.channels.ao[0]} twice")
    elif max(daq.channels.ao) >= caps.ao_channels:
        problems.append(
            f"it has {caps.ao_channels} D/A channels and the rig writes channels "
            f"{list(daq.channels.ao)} (daq.channels.ao)"
        )
    elif output_range(caps, rig) is None:
        offered = ", ".join(caps.ao_ranges) or "none"
        problems.append(
            f"its D/A ranges ({offered}) do not hold the rig's {_volts(daq.ao_range)} "
            f"(daq.ao_range), so it cannot drive the bipolar amplifier; boards that fit: "
            f"{BOARDS_THAT_FIT}"
        )
    return problems


def run_ranges(caps: DeviceCaps, rig: RigConfig, name: str) -> tuple[str, str]:
    """The (A/D, D/A) range names to run `rig` on; `BoardOpenError` naming every misfit."""
    ai_range, ao_range = input_range(caps, rig), output_range(caps, rig)
    problems = fit_problems(caps, rig)
    if problems or ai_range is None or ao_range is None:
        raise BoardOpenError(f"{name} cannot run rig {rig.name}: " + "; ".join(problems))
    return ai_range, ao_range
