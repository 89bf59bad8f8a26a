"""The uldaq package: imported only when an MCC board is used, and what it reports.

`import uldaq` loads libuldaq.so through ctypes at once, so a missing library shows as
`OSError` there (not `ImportError`); it becomes `DriverMissingError` with the install
hint. Only USB devices are listed: an Ethernet inventory broadcasts on the network.
"""

from __future__ import annotations

import contextlib
from typing import Any

from prctl.boards.mcc.errors import INSTALL_HINT, ul_error
from prctl.boards.mcc.fit import DeviceCaps
from prctl.boards.mcc.pacing import ConverterPacer, PacerCaps
from prctl.boards.mcc.selection import Listed
from prctl.errors import BoardError, BoardOpenError, DriverMissingError

#: input modes as the rig config spells them -> uldaq.AiInputMode names
INPUT_MODES = {"single-ended": "SINGLE_ENDED", "differential": "DIFFERENTIAL"}


def import_uldaq() -> Any:
    """The `uldaq` module, or `DriverMissingError` when libuldaq is not installed."""
    try:
        import uldaq
    except OSError as exc:
        raise DriverMissingError(
            f"libuldaq, MCC's driver library, cannot be loaded ({exc})", hint=INSTALL_HINT
        ) from None
    return uldaq


def error_name(ul: Any, exc: BaseException) -> str:
    """The uldaq error name of `exc`, or its type for anything that is not a ULException."""
    if isinstance(exc, ul.ULException):
        return str(exc.error_code.name)
    return type(exc).__name__


def board_error(ul: Any, exc: Exception, doing: str, *, opening: bool) -> BoardError:
    """`exc` raised by uldaq while `doing`, as the prctl error a caller can act on."""
    if isinstance(exc, ul.ULException):
        code = exc.error_code
        return ul_error(code.name, int(code), exc.error_message, doing, opening=opening)
    kind = BoardOpenError if opening else BoardError
    return kind(f"{doing}: {type(exc).__name__}: {exc}")


def inventory(ul: Any, doing: str) -> list[Any]:
    """The descriptors of the MCC USB devices plugged in."""
    try:
        return list(ul.get_daq_device_inventory(ul.InterfaceType.USB))
    except Exception as exc:
        raise board_error(ul, exc, doing, opening=True) from exc


def listed(descriptors: list[Any]) -> list[Listed]:
    return [
        Listed(index=i, product=d.product_name, serial=d.unique_id)
        for i, d in enumerate(descriptors)
    ]


def capabilities(ul: Any, device: Any, listed_as: Listed) -> DeviceCaps:
    """What a device offers; its info needs no connection."""
    ai, ao = device.get_ai_device(), device.get_ao_device()
    ai_channels: dict[str, int] = {}
    ai_ranges: dict[str, tuple[str, ...]] = {}
    ai_bits = 0
    if ai is not None:
        info = ai.get_info()
        ai_bits = int(info.get_resolution())
        for mode, name in INPUT_MODES.items():
            ul_mode = ul.AiInputMode[name]
            ai_channels[mode] = int(info.get_num_chans_by_mode(ul_mode))
            ai_ranges[mode] = tuple(r.name for r in info.get_ranges(ul_mode))
    ao_channels, ao_ranges, ao_bits = 0, (), 0
    if ao is not None:
        info = ao.get_info()
        ao_channels = int(info.get_num_chans())
        ao_ranges = tuple(r.name for r in info.get_ranges())
        ao_bits = int(info.get_resolution())
    return DeviceCaps(
        product=listed_as.product,
        serial=listed_as.serial,
        ai_channels=ai_channels,
        ai_ranges=ai_ranges,
        ai_bits=ai_bits,
        ao_channels=ao_channels,
        ao_ranges=ao_ranges,
        ao_bits=ao_bits,
    )


def _pacer(info: Any) -> ConverterPacer:
    """A converter's pacer from its `AoInfo` / `AiInfo`; its rates are read only when it
    has one (without, the library has none to report)."""
    if info is None or not info.has_pacer():
        return ConverterPacer(has_pacer=False, min_rate=0.0, max_rate=0.0, max_throughput=0.0)
    return ConverterPacer(
        has_pacer=True,
        min_rate=float(info.get_min_scan_rate()),
        max_rate=float(info.get_max_scan_rate()),
        max_throughput=float(info.get_max_throughput()),
    )


def pacer_caps(device: Any, product: str) -> PacerCaps:
    """Both converters' pacers; like the rest of the info, read without connecting."""
    ai, ao = device.get_ai_device(), device.get_ao_device()
    return PacerCaps(
        product=product,
        ao=_pacer(None if ao is None else ao.get_info()),
        ai=_pacer(None if ai is None else ai.get_info()),
    )


def release(device: Any) -> None:
    """Disconnect and free a device, whatever state it is in.

    Errors are dropped: this runs after the outputs were zeroed (or while the error of
    zeroing them propagates), and a device that is gone has nothing to add.
    """
    with contextlib.suppress(Exception):
        if device.is_connected():
            device.disconnect()
    with contextlib.suppress(Exception):
        device.release()
