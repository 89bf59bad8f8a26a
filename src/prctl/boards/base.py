"""The board interface every backend implements.

One call reads all four A/D channels and one call writes both D/A channels per tick, so
the loop's I/O time is two measurable calls whatever the backend.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import TracebackType
from typing import Protocol, Self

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

    def describe(self) -> str:
        return (
            f"{self.backend}: {self.product} (serial {self.serial}), "
            f"{self.ai_channels} A/D {self.ai_range_v[0]:+g}..{self.ai_range_v[1]:+g} V "
            f"{self.ai_bits}-bit, {self.ao_channels} D/A "
            f"{self.ao_range_v[0]:+g}..{self.ao_range_v[1]:+g} V {self.ao_bits}-bit"
        )


class Board(Protocol):
    """A DAQ board as the control loop sees it.

    `write_outputs` takes D/A volts (the amplifier's input, before its gain of 2); a
    backend clamps them to the rig's D/A range. `close` zeroes the outputs first.
    Any failure is raised as `prctl.errors.BoardError` (or a subclass).
    """

    @property
    def info(self) -> BoardInfo: ...

    def read_inputs(self) -> Inputs: ...

    def write_outputs(self, ao0_v: float, ao1_v: float) -> None: ...

    def zero(self) -> None: ...

    def close(self) -> None: ...

    def __enter__(self) -> Board: ...

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None: ...


class BoardBase:
    """Shared context-manager and close-zeroes-first behaviour for backends."""

    def zero(self) -> None:
        raise NotImplementedError

    def _release(self) -> None:
        """Free the device; called by `close` after the outputs are zeroed."""

    def close(self) -> None:
        try:
            self.zero()
        finally:
            self._release()

    def __enter__(self) -> Self:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()
