"""MCC DAQ boards through MCC's libuldaq (`uldaq://`; docs/design.md §7, §10).

Each `read_inputs` makes one `a_in` per channel (the library has no single-call,
multi-channel single-point read), in the rig's input mode at the rig's A/D range
(BIP5VOLTS). Each `write_outputs` is one `a_out_list` over the rig's two D/A channels
(any channel between them is held at 0 V), opened at the narrowest range holding the
rig's ±5 V (BIP10VOLTS: no USB output offers ±5 V) and clamped to ±5 V here, since the
library refuses an out-of-range value instead of clamping it. `zero` writes 0 V to
every D/A channel of the device, so `prctl zero` leaves no output live. The outputs
are zeroed at open, on close, and before any failed call's error is raised.

On a device whose converters have pacers (`pacing`), `start_paced` plays a whole table
on the device's clock (`playback`); while it plays, `zero` and `close` stop both scans
before they write 0 V, since the library refuses single-point output during a scan.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any, TypeVar

import numpy as np
from numpy.typing import NDArray

from prctl.boards.backend import Capabilities
from prctl.boards.base import BoardBase, BoardInfo, Inputs, after_zeroing, clamp_outputs
from prctl.boards.mcc.driver import (
    INPUT_MODES,
    board_error,
    capabilities,
    error_name,
    import_uldaq,
    inventory,
    listed,
    pacer_caps,
    release,
)
from prctl.boards.mcc.fit import DeviceCaps, run_ranges
from prctl.boards.mcc.pacing import PacerCaps, pacing_refusal
from prctl.boards.mcc.playback import MccPlayback, ScanChannels, ScanSetup
from prctl.boards.mcc.selection import select_device
from prctl.boards.paced import check_table
from prctl.errors import BoardError, BoardOpenError

if TYPE_CHECKING:
    from prctl.boards.registry import BoardUrl
    from prctl.clock import Clock
    from prctl.config import RigConfig

FORM = "uldaq://[SERIAL or PRODUCT][?serial=SERIAL&product=PRODUCT&index=N]"
OPTIONS = frozenset({"serial", "product", "index"})
#: real hardware, in real time; devices with pacers play a table on their own clock
CAPABILITIES = Capabilities(pacing=True)

T = TypeVar("T")


class MccBoard(BoardBase):
    """A connected MCC device serving one rig; made by `open_board`."""

    def __init__(
        self,
        ul: Any,
        device: Any,
        caps: DeviceCaps,
        pacers: PacerCaps,
        rig: RigConfig,
        name: str,
        ranges: tuple[str, str],
    ) -> None:
        ai_range, ao_range = ranges
        self._ul = ul
        self._device = device
        self._ai = device.get_ai_device()
        self._ao = device.get_ao_device()
        self._name = name
        self._mode = ul.AiInputMode[INPUT_MODES[rig.daq.input_mode]]
        self._ai_range = ul.Range[ai_range]
        self._ao_range = ul.Range[ao_range]
        self._ai_channels = rig.daq.channels.ai
        self._ao_channels = rig.daq.channels.ao
        self._ao_limits = rig.daq.ao_range
        self._ao_count = caps.ao_channels
        self._pacers = pacers
        self._scans = ScanSetup(
            ul=ul,
            ai=self._ai,
            ao=self._ao,
            ai_channels=ScanChannels.of(self._ai_channels),
            ao_channels=ScanChannels.of(self._ao_channels),
            input_mode=self._mode,
            ai_range=self._ai_range,
            ao_range=self._ao_range,
            fail=self._error,
            write_zero=self._write_zero,
        )
        #: the table playing or last played: its scans' buffers stay alive with it
        self._playback: MccPlayback | None = None
        self._info = BoardInfo(
            backend="uldaq",
            product=caps.product,
            serial=caps.serial,
            ai_channels=len(self._ai_channels),
            ao_channels=len(self._ao_channels),
            ai_range_v=rig.daq.ai_range,
            ao_range_v=rig.daq.ao_range,
            ai_bits=caps.ai_bits,
            ao_bits=caps.ao_bits,
        )

    @property
    def info(self) -> BoardInfo:
        return self._info

    def read_inputs(self) -> Inputs:
        self._ensure_open()
        flag = self._ul.AInFlag.DEFAULT
        v0, v1, v2, v3 = (
            self._call(
                f"reading A/D channel {ch}", self._ai.a_in, ch, self._mode, self._ai_range, flag
            )
            for ch in self._ai_channels
        )
        return (float(v0), float(v1), float(v2), float(v3))

    def write_outputs(self, ao0_v: float, ao1_v: float) -> None:
        self._ensure_open()
        try:
            volts = clamp_outputs(ao0_v, ao1_v, self._ao_limits)
        except BoardError as error:
            raise self._zeroed(error) from None
        low, high = min(self._ao_channels), max(self._ao_channels)
        data = [0.0] * (high - low + 1)
        for channel, value in zip(self._ao_channels, volts, strict=True):
            data[channel - low] = value
        self._call("writing the D/A outputs", self._write, low, data)

    def zero(self) -> None:
        self._ensure_open()
        if self._playback is not None:
            self._playback.stop()
            return
        try:
            self._write_zero()
        except Exception as exc:
            raise self._error(exc, "zeroing the D/A outputs") from exc

    def pacing_refusal(self, period_s: float, samples: int) -> str | None:
        if samples < 1:
            return "a paced table needs at least one sample"
        scans = self._scans
        return pacing_refusal(
            self._pacers, period_s, scans.ao_channels.width, scans.ai_channels.width
        )

    def start_paced(self, table_v: NDArray[np.float64], period_s: float) -> MccPlayback:
        self._ensure_open()
        refusal = self.pacing_refusal(period_s, len(table_v))
        if refusal is not None:
            raise self._zeroed(BoardError(f"{self._name}: cannot pace: {refusal}"))
        try:
            check_table(table_v)
        except BoardError as error:
            raise self._zeroed(error) from None
        if self._playback is not None:
            self._playback.stop()
        low, high = self._ao_limits
        try:
            self._playback = MccPlayback.start(self._scans, np.clip(table_v, low, high), period_s)
        except BoardError as error:
            raise self._zeroed(error) from None
        return self._playback

    def _write(self, low: int, data: list[float]) -> None:
        ranges = [self._ao_range] * len(data)
        flag = self._ul.AOutListFlag.DEFAULT
        self._ao.a_out_list(low, low + len(data) - 1, ranges, flag, data)

    def _write_zero(self) -> None:
        self._write(0, [0.0] * self._ao_count)

    def _error(self, exc: Exception, doing: str) -> BoardError:
        return board_error(self._ul, exc, f"{self._name}: {doing}", opening=False)

    def _call(self, doing: str, call: Callable[..., T], *args: Any) -> T:
        try:
            return call(*args)
        except Exception as exc:
            raise self._zeroed(self._error(exc, doing)) from exc

    def _zeroed(self, error: BoardError) -> BoardError:
        """`error` once the outputs have been zeroed, or saying that zeroing failed too."""
        try:
            if self._playback is not None:
                self._playback.halt()  # the 0 V write below says whether the device answers
            self._write_zero()
        except Exception as exc:
            return after_zeroing(error, error_name(self._ul, exc))
        return after_zeroing(error, None)

    def _release(self) -> None:
        release(self._device)


def open_board(url: BoardUrl, rig: RigConfig, clock: Clock) -> MccBoard:
    """Find, check and connect the device `url` names, with its outputs at 0 V."""
    del clock  # real hardware keeps real time: only the simulator follows the clock
    ul = import_uldaq()
    descriptors = inventory(ul, f"{url.text}: listing the MCC devices")
    chosen = select_device(url, listed(descriptors))
    name = f"{url.text} ({chosen.product} serial {chosen.serial})"
    try:
        device = ul.DaqDevice(descriptors[chosen.index])
    except Exception as exc:
        raise board_error(ul, exc, f"{name}: creating the device", opening=True) from exc
    try:
        caps = capabilities(ul, device, chosen)
        ranges = run_ranges(caps, rig, name)  # refused before anything is connected
        try:
            device.connect()
        except Exception as exc:
            raise board_error(ul, exc, f"{name}: connecting", opening=True) from exc
        board = MccBoard(ul, device, caps, pacer_caps(device, caps.product), rig, name, ranges)
        try:
            board.zero()
        except BoardError as exc:
            raise BoardOpenError(str(exc), code=exc.code) from exc
    except BaseException:
        release(device)
        raise
    return board
