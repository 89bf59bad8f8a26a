"""Whether a serial bridge, as its HELLO reply describes it, can run a rig.

The rig's `[daq]` section says what the converters must be: the bridge needs the
channels the rig names, an A/D range holding the rig's (the pots are scaled for it), a
D/A range holding the rig's (the amplifier is bipolar), and at least the resolution
the rig config states, since the run's thresholds are computed from it. The
ATmega328P bridge's 10-bit A/D therefore needs `daq.ai_bits = 10` in the rig config.
"""

from __future__ import annotations

from prctl.boards.serial.protocol import HelloReply
from prctl.config import RigConfig
from prctl.errors import BoardOpenError


def _volts(volt_range: tuple[float, float]) -> str:
    return f"{volt_range[0]:+g}..{volt_range[1]:+g} V"


def _holds(outer: tuple[float, float], inner: tuple[float, float]) -> bool:
    # HELLO ranges are whole millivolts: allow for the rig's volts not being so.
    return outer[0] <= inner[0] + 5e-4 and inner[1] - 5e-4 <= outer[1]


def fit_problems(hello: HelloReply, rig: RigConfig) -> list[str]:
    """Why this bridge cannot run `rig`, one phrase per problem; empty when it fits.

    The protocol version and the channel counts are `HelloReply.require`'s to check.
    """
    daq = rig.daq
    problems = []
    if daq.channels.ao[0] == daq.channels.ao[1]:
        problems.append(f"daq.channels.ao names D/A channel {daq.channels.ao[0]} twice")
    for name, have_range, want_range, key, why in (
        ("A/D", hello.ai_range_v, daq.ai_range, "daq.ai_range", "the pots are scaled for it"),
        ("D/A", hello.ao_range_v, daq.ao_range, "daq.ao_range", "the amplifier is bipolar"),
    ):
        if not _holds(have_range, want_range):
            problems.append(
                f"its {name} range {_volts(have_range)} does not hold the rig's "
                f"{_volts(want_range)} ({key}; {why})"
            )
    for name, have_bits, want_bits, key in (
        ("A/D", hello.ai_bits, daq.ai_bits, "daq.ai_bits"),
        ("D/A", hello.ao_bits, daq.ao_bits, "daq.ao_bits"),
    ):
        if have_bits < want_bits:
            problems.append(
                f"its {name} has {have_bits} bits and the rig config says {want_bits} "
                f"({key}: set it to {have_bits} in a copy of the rig config to run on it)"
            )
    return problems


def check_fit(hello: HelloReply, rig: RigConfig, name: str) -> None:
    """`BoardOpenError` naming every misfit, before anything moves."""
    hello.require(
        ai_channels=max(rig.daq.channels.ai) + 1, ao_channels=max(rig.daq.channels.ao) + 1
    )
    problems = fit_problems(hello, rig)
    if problems:
        raise BoardOpenError(
            f"{name} ({hello.device_id}) cannot run rig {rig.name}: " + "; ".join(problems)
        )
