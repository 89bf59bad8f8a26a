"""The board interface every backend implements.

One call reads all four A/D channels and one call writes both D/A channels per tick, so
the loop's I/O time is two measurable calls whatever the backend.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from types import TracebackType
from typing import Protocol, TypeVar

import numpy as np
from numpy.typing import NDArray

from prctl.boards.paced import NO_PACER, PacedPlayback
from prctl.closing import Closing
from prctl.errors import BoardError

#: Volts on A/D channels 0..3 (0: theta command loop-back, 1: theta pot,
#: 2: xoa command loop-back, 3: xoa pot), in that order.
Inputs = tuple[float, float, float, float]


@dataclass(frozen=True)
class BoardInfo:
    """What a backend reports about the device behind it."""

    backend: str
    product: str
    serial: str
    ai_channels: int
    ao_channels: int
    ai_range_v: tuple[float, float]
    ao_range_v: tuple[float, float]
    ai_bits: int
    ao_bits: int
    #: for a backend that awaits each reply (the serial bridge): how long it waits, and
    #: the slowest round trip measured at open (None: the timeout was given)
    reply_timeout_s: float | None = None
    round_trip_s: float | None = None

    def describe(self) -> str:
        text = (
            f"{self.backend}: {self.product} (serial {self.serial}), "
            f"{self.ai_channels} A/D {self.ai_range_v[0]:+g}..{self.ai_range_v[1]:+g} V "
            f"{self.ai_bits}-bit, {self.ao_channels} D/A "
            f"{self.ao_range_v[0]:+g}..{self.ao_range_v[1]:+g} V {self.ao_bits}-bit"
        )
        if self.reply_timeout_s is not None:
            text += f", replies within {self.reply_timeout_s * 1e3:.2f} ms"
            if self.round_trip_s is not None:
                text += f" (round trip {self.round_trip_s * 1e3:.2f} ms measured)"
        return text


class Board(Protocol):
    """A DAQ board as the control loop sees it.

    `write_outputs` takes D/A volts (the amplifier's input, before its gain of 2); a
    backend clamps them to the rig's D/A range (`clamp_outputs`). `zero` drives every
    D/A output the backend can reach to 0 V, the rig's two at least. `close` zeroes
    the outputs first, and a second `close` does nothing; any other call on a closed
    board raises `BoardError`. Any failure is raised as `prctl.errors.BoardError` (or
    a subclass); the caller then zeroes the outputs (a backend that can still reach its
    device, as uldaq's, has tried to already).
    """

    @property
    def info(self) -> BoardInfo: ...

    def read_inputs(self) -> Inputs: ...

    def write_outputs(self, ao0_v: float, ao1_v: float) -> None: ...

    def zero(self) -> None: ...

    def link_counts(self) -> dict[str, int]:
        """What the link to the device survived without failing, counted since it opened
        (meta.json's `board_counts`; empty for a backend with nothing to count)."""
        ...

    def pacing_refusal(self, period_s: float, samples: int) -> str | None:
        """None when this board can play `samples` samples at `period_s` on its own clock
        (`prctl.boards.paced`), else why not, in words for the user (no AO pacer on
        this device, the rate out of its range ...)."""
        ...

    def start_paced(self, table_v: NDArray[np.float64], period_s: float) -> PacedPlayback:
        """Upload `table_v` ((n, 2) D/A volts, already clamped, ending with at least one
        row of 0 V) and start playing it at `period_s`, with A/D scans of the four
        channels on the same clock. `BoardError` when the board refuses or fails; only
        after `pacing_refusal` said None."""
        ...

    def close(self) -> None: ...

    def __enter__(self) -> Board: ...

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None: ...


def clamp_outputs(
    ao0_v: float, ao1_v: float, volt_range: tuple[float, float]
) -> tuple[float, float]:
    """Both D/A volts limited to `volt_range`; a NaN or infinite command is a fault."""
    low, high = volt_range
    for name, volts in (("ao0", ao0_v), ("ao1", ao1_v)):
        if not math.isfinite(volts):
            raise BoardError(f"D/A command {name} = {volts!r} V is not a finite voltage")
    return (min(max(ao0_v, low), high), min(max(ao1_v, low), high))


E = TypeVar("E", bound=Exception)


def zero_with_retries(zero: Callable[[], object], attempts: int, catching: type[E]) -> E | None:
    """Call `zero` until it returns, at most `attempts` times (at least once).

    None once a call returned, else the last call's error. Zeroing is retried because
    its first try can meet what the fault left behind (a serial reply still on its
    way, a USB call that times out once); only `catching` errors are retried, anything
    else propagates at once.
    """
    for _ in range(attempts - 1):
        try:
            zero()
        except catching:
            continue
        return None
    try:
        zero()
    except catching as exc:
        return exc
    return None


def after_zeroing(error: BoardError, failure: str | None) -> BoardError:
    """`error` saying what became of the outputs once the backend tried to zero them:
    `failure` is why that failed too, None if it worked."""
    note = "outputs zeroed" if failure is None else f"zeroing the outputs failed too ({failure})"
    return type(error)(f"{error}; {note}", code=error.code)


class BoardBase(Closing):
    """Shared behaviour for backends: close zeroes first, once; a context manager.

    Subclasses override `zero` and `_release`, and call `_ensure_open` at the top of
    each I/O method so a closed board refuses use instead of touching a freed device.
    """

    _closed: bool = False

    def zero(self) -> None:
        raise NotImplementedError

    def link_counts(self) -> dict[str, int]:
        return {}

    def pacing_refusal(self, period_s: float, samples: int) -> str | None:
        """Cannot pace unless a backend says it can (`Capabilities.pacing`)."""
        del period_s, samples
        return NO_PACER

    def start_paced(self, table_v: NDArray[np.float64], period_s: float) -> PacedPlayback:
        del table_v, period_s
        raise BoardError(NO_PACER)

    def _release(self) -> None:
        """Free the device; called by `close` after the outputs are zeroed."""

    def _ensure_open(self) -> None:
        if self._closed:
            raise BoardError("the board is closed; open it again to use it")

    def close(self) -> None:
        if self._closed:
            return
        try:
            self.zero()
        finally:
            self._closed = True
            self._release()
