"""A table playing on an MCC device's pacers: `a_out_scan` of the D/A, `a_in_scan` of the A/D.

No call starts both scans at once, so the A/D scan starts first and the D/A scan right
after it, both at the same rate on the same crystal: A/D scan k is then sampled a
fraction of a period before D/A sample k goes out, so it reads the outputs of sample
k - 1, as the host loop reads its inputs before it writes a tick's outputs. Should the
host be held between the two calls for longer than a period, the first A/D scans saw
none of the table yet and are skipped (the A/D scan has `START_SLACK_S` of scans
beyond the table for that); the loop-back channels (A/D 0 and 2) show in the record
where the D/A scan began.

Where the move is comes from the A/D scan's count, never the D/A's: libuldaq counts
D/A samples as it hands them to USB transfers, up to 32 transfers and a FIFO ahead of
the converter. The A/D count arrives in USB-packet bursts, so a poll returns 0..n rows.
Both scan buffers stay referenced here until the scans have stopped: the library reads
and writes them from its own thread for as long as a scan runs.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from prctl.boards.paced import PacedRows, no_rows
from prctl.errors import BoardError

#: A/D scans beyond the table, for the host held between the two scans' starts
START_SLACK_S = 0.1


@dataclass(frozen=True)
class ScanChannels:
    """A contiguous span of channels one scan covers, and where the rig's are in it."""

    low: int
    high: int
    #: position within low..high of each rig channel, in the rig's order
    columns: tuple[int, ...]

    @classmethod
    def of(cls, channels: tuple[int, ...]) -> ScanChannels:
        low = min(channels)
        return cls(low, max(channels), tuple(c - low for c in channels))

    @property
    def width(self) -> int:
        return self.high - self.low + 1


@dataclass(frozen=True)
class ScanSetup:
    """What both scans are started with (from the open board)."""

    ul: Any
    ai: Any
    ao: Any
    ai_channels: ScanChannels
    ao_channels: ScanChannels
    input_mode: Any
    ai_range: Any
    ao_range: Any
    #: the uldaq exception as the prctl error saying what was being done
    fail: Callable[[Exception, str], BoardError]
    #: 0 V on every D/A channel of the device (one `a_out_list`)
    write_zero: Callable[[], None]


def scans_skipped(ai_started: float, ao_started: float, rate_hz: float) -> int:
    """A/D scans taken before the D/A scan's first sample was out for one of them.

    A/D scan k samples at ai_started + k/rate and sees D/A sample
    floor(k - (ao_started - ai_started) * rate); row 0 is the scan that sees the
    outputs before sample 0, so the scans before it are skipped (none when the D/A
    started within a period of the A/D, as it does unless the host was held).
    """
    lag = max(1, math.ceil((ao_started - ai_started) * rate_hz))
    return lag - 1


class MccPlayback:
    """The table playing on the device (see the module's docstring); made by `start`."""

    def __init__(
        self,
        setup: ScanSetup,
        table_v: NDArray[np.float64],
        rate_hz: float,
        ai_buffer: Any,
        ao_buffer: Any,
        skipped: int,
    ) -> None:
        self.rate_hz = rate_hz
        self._setup = setup
        self._table = table_v
        self._ai_buffer = ai_buffer
        self._ao_buffer = ao_buffer
        # a view: the library fills the buffer while the scan runs (a copy would not see it)
        self._ai_samples = np.frombuffer(ai_buffer, dtype=np.float64).reshape(
            -1, setup.ai_channels.width
        )
        self._skipped = skipped
        self._returned = 0
        #: A/D scans the table's rows have seen, from the first row's on (its count)
        self._scanned = 0

    @classmethod
    def start(cls, setup: ScanSetup, table_v: NDArray[np.float64], period_s: float) -> MccPlayback:
        """Upload `table_v` and start both scans; both stopped again if either fails."""
        ul, n = setup.ul, len(table_v)
        rate = 1.0 / period_s
        slack = math.ceil(START_SLACK_S * rate)
        ai_buffer = ul.create_float_buffer(setup.ai_channels.width, n + slack)
        ao_buffer = ul.create_float_buffer(setup.ao_channels.width, n)
        frame = np.zeros((n, setup.ao_channels.width))
        frame[:, list(setup.ao_channels.columns)] = table_v
        np.frombuffer(ao_buffer, dtype=np.float64)[:] = frame.ravel()
        options = ul.ScanOption.DEFAULTIO
        ai, ao = setup.ai_channels, setup.ao_channels
        doing = "starting the A/D scan"
        try:
            ai_started = time.monotonic()
            ai_rate = setup.ai.a_in_scan(
                ai.low, ai.high, setup.input_mode, setup.ai_range, n + slack, rate,
                options, ul.AInScanFlag.DEFAULT, ai_buffer,
            )  # fmt: skip
            doing = "starting the D/A scan"
            ao_started = time.monotonic()
            ao_rate = setup.ao.a_out_scan(
                ao.low, ao.high, setup.ao_range, n, rate, options, ul.AOutScanFlag.DEFAULT,
                ao_buffer,
            )  # fmt: skip
        except Exception as exc:
            error = setup.fail(exc, doing)
            halt(setup)
            raise error from exc
        skipped = scans_skipped(ai_started, ao_started, float(ai_rate))
        playback = cls(setup, table_v, float(ao_rate), ai_buffer, ao_buffer, skipped)
        if float(ai_rate) != float(ao_rate) or skipped >= slack:
            halt(setup)
            raise BoardError(playback._misstart(float(ai_rate), ao_started - ai_started))
        return playback

    def _misstart(self, ai_rate: float, apart_s: float) -> str:
        if ai_rate != self.rate_hz:
            return (
                f"the A/D pacer set {ai_rate:g} Hz and the D/A's {self.rate_hz:g} Hz: "
                "they cannot record the move on one clock"
            )
        return (
            f"the D/A scan started {apart_s * 1e3:.1f} ms after the A/D scan, more than "
            f"its {START_SLACK_S * 1e3:g} ms of slack: the host was held; run again"
        )

    @property
    def finished(self) -> bool:
        """Every row returned, and one A/D scan more: the row of the last sample was
        scanned just before that sample went out, the next scan just after."""
        return self._returned >= len(self._table) and self._scanned > len(self._table)

    def poll(self) -> PacedRows:
        setup = self._setup
        try:
            ai_status, ai_transfer = setup.ai.get_scan_status()
            setup.ao.get_scan_status()  # raises on a D/A scan's error (an underrun)
        except Exception as exc:
            raise setup.fail(exc, "polling the scans") from exc
        first = self._returned
        scanned = int(ai_transfer.current_scan_count) - self._skipped
        self._scanned = max(self._scanned, scanned)
        end = min(max(scanned, first), len(self._table))
        if end == first:
            if ai_status != setup.ul.ScanStatus.RUNNING and not self.finished:
                raise BoardError(
                    f"the A/D scan stopped after {first} of the table's {len(self._table)} samples"
                )
            return no_rows(first)
        self._returned = end
        scans = self._ai_samples[first + self._skipped : end + self._skipped]
        inputs = scans[:, list(setup.ai_channels.columns)]  # a copy, by the rig's order
        return PacedRows(first, inputs, self._table[first:end].copy())

    def halt(self) -> BoardError | None:
        """Both scans stopped (see `halt`)."""
        return halt(self._setup)

    def stop(self) -> None:
        """Both scans stopped, then 0 V written (the D/A holds its last code after a stop);
        the write is tried even when a stop failed, and the first failure raised."""
        failure = halt(self._setup)
        try:
            self._setup.write_zero()
        except Exception as exc:
            failure = failure or self._setup.fail(exc, "zeroing the D/A outputs")
        if failure is not None:
            raise failure


def halt(setup: ScanSetup) -> BoardError | None:
    """Stop the D/A scan, then the A/D scan, whatever state each is in (stopping an idle
    scan is no error); the first failure, after trying both."""
    failure: BoardError | None = None
    for device, what in ((setup.ao, "stopping the D/A scan"), (setup.ai, "stopping the A/D scan")):
        try:
            device.scan_stop()
        except Exception as exc:
            failure = failure or setup.fail(exc, what)
    return failure
