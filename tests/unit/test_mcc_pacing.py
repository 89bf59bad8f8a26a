"""Whether an MCC device can pace (prctl.boards.mcc.pacing) and how the two scans' starts
line up (prctl.boards.mcc.playback.scans_skipped), on plain data."""

from __future__ import annotations

import pytest

from prctl.boards.mcc.pacing import ConverterPacer, PacerCaps, pacing_refusal
from prctl.boards.mcc.playback import ScanChannels, scans_skipped

GX_2AO = ConverterPacer(has_pacer=True, min_rate=0.0149, max_rate=500e3, max_throughput=500e3)
NONE = ConverterPacer(has_pacer=False, min_rate=0.0, max_rate=0.0, max_throughput=0.0)


def caps(ao: ConverterPacer = GX_2AO, ai: ConverterPacer = GX_2AO) -> PacerCaps:
    return PacerCaps(product="USB-1608GX-2AO", ao=ao, ai=ai)


def test_a_device_with_both_pacers_paces_at_100_hz() -> None:
    assert pacing_refusal(caps(), 0.01, 2, 4) is None


@pytest.mark.parametrize(
    ("device", "why"),
    [
        (caps(ao=NONE), "the USB-1608GX-2AO's D/A has no pacer"),
        (caps(ai=NONE), "the USB-1608GX-2AO's A/D has no pacer"),
    ],
)
def test_a_missing_pacer_is_named(device: PacerCaps, why: str) -> None:
    assert pacing_refusal(device, 0.01, 2, 4) == why


def test_a_rate_below_the_pacers_minimum_is_refused() -> None:
    # the DT9837's D/A starts at 10 kS/s: no 100 Hz (the library would not say so)
    dt9837 = ConverterPacer(has_pacer=True, min_rate=10e3, max_rate=96e3, max_throughput=192e3)
    why = pacing_refusal(caps(ao=dt9837), 0.01, 2, 4)
    assert why is not None
    assert "D/A pacer runs at 10000...96000 Hz, not at the 100 Hz of a 10 ms period" in why


def test_the_throughput_over_all_scanned_channels_counts() -> None:
    slow = ConverterPacer(has_pacer=True, min_rate=1.0, max_rate=1000.0, max_throughput=1000.0)
    assert pacing_refusal(caps(ai=slow), 1 / 300, 2, 4) is not None  # 4 x 300 > 1000
    assert pacing_refusal(caps(ai=slow), 1 / 220, 2, 5) is not None  # 5 x 220 > 1000
    assert pacing_refusal(caps(ai=slow), 1 / 100, 2, 4) is None


def test_scan_channels_span_the_rigs_channels() -> None:
    span = ScanChannels.of((2, 0, 3, 1))
    assert (span.low, span.high, span.width, span.columns) == (0, 3, 4, (2, 0, 3, 1))


@pytest.mark.parametrize(
    ("apart_s", "skipped"),
    [(0.0, 0), (0.0004, 0), (0.0099, 0), (0.0101, 1), (0.035, 3)],
)
def test_scans_before_the_d_a_started_are_skipped(apart_s: float, skipped: int) -> None:
    assert scans_skipped(100.0, 100.0 + apart_s, 100.0) == skipped
