"""Whether an MCC device can play a table on its own clock, decided on plain data.

A board-paced move needs the D/A to have a pacer (`AoInfo.has_pacer()`; the USB-202/205,
USB-3100 series and E-1608 have none) and the A/D too, since its scan records the
move on the same clock; and the period's rate within both pacers' range and within
what each converter can carry over all the channels it scans. The library checks
only the maximum when a scan starts (a lower rate is silently slowed to the slowest
period), so the minimum is checked here. `PacerCaps` is read from the device's info
without connecting, so `prctl boards` can say it before anyone opens the device.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class ConverterPacer:
    """One converter's pacer (uldaq `AoInfo` / `AiInfo`); rates in Hz."""

    has_pacer: bool
    min_rate: float
    max_rate: float
    #: samples per second over all the scanned channels together
    max_throughput: float


@dataclass(frozen=True)
class PacerCaps:
    """Both converters' pacers of one device."""

    product: str
    ao: ConverterPacer
    ai: ConverterPacer


def pacing_refusal(
    caps: PacerCaps, period_s: float, ao_channels: int, ai_channels: int
) -> str | None:
    """None when `caps`' device can scan `ao_channels` D/A and `ai_channels` A/D channels
    every `period_s` on its pacers, else why not, in words for the user."""
    rate = 1.0 / period_s
    for name, pacer, channels in (("D/A", caps.ao, ao_channels), ("A/D", caps.ai, ai_channels)):
        if not pacer.has_pacer:
            return f"the {caps.product}'s {name} has no pacer"
        if not pacer.min_rate <= rate <= pacer.max_rate:
            return (
                f"the {caps.product}'s {name} pacer runs at {pacer.min_rate:g}..."
                f"{pacer.max_rate:g} Hz, not at the {rate:g} Hz of a {period_s * 1e3:g} ms "
                "period (control.period)"
            )
        if rate * channels > pacer.max_throughput:
            return (
                f"the {caps.product}'s {name} carries {pacer.max_throughput:g} samples/s, "
                f"not {channels} channels at {rate:g} Hz"
            )
    return None
