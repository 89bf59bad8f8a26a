"""Checking a board URL's query options: each problem one `BoardUrlError` line, with the form."""

from __future__ import annotations

from prctl.boards.registry import BoardUrl
from prctl.errors import BoardUrlError, ConfigError
from prctl.text import shown
from prctl.units import cli_quantity


def option_error(url: BoardUrl, message: str, form: str) -> BoardUrlError:
    return BoardUrlError(f"board URL {shown(url.text)}: {message}; expected {form}")


def require_values(url: BoardUrl, form: str) -> None:
    """Refuse an option given without a value (`?seed=`)."""
    for key, text in url.options.items():
        if not text:
            raise option_error(url, f"option {shown(key)} has no value", form)


def quantity(
    url: BoardUrl, key: str, text: str, *, bare_unit: str, si_unit: str, form: str
) -> float:
    """A finite option value in SI; a bare number is in `bare_unit`."""
    try:
        return cli_quantity(text, bare_unit=bare_unit, si_unit=si_unit, option=key)
    except ConfigError as exc:
        raise option_error(url, str(exc), form) from None
