"""uldaq error codes as prctl errors (prctl.boards.mcc.errors)."""

from __future__ import annotations

import pytest

from prctl.boards.mcc.errors import ul_error
from prctl.errors import BoardError, BoardOpenError, BoardTimeoutError


@pytest.mark.parametrize(
    ("name", "kind", "hint"),
    [
        ("DEAD_DEV", BoardTimeoutError, "the board stopped answering (a USB timeout)"),
        ("TIMEDOUT", BoardTimeoutError, "the board did not answer in time"),
        ("DEV_NOT_CONNECTED", BoardError, "check the USB cable and the board's power"),
        ("USB_DEV_NO_PERMISSION", BoardError, "install the udev rule hal/udev/60-prctl.rules"),
        ("USB_INTERFACE_CLAIMED", BoardError, "another program holds the board"),
        ("BAD_AI_CHAN", BoardError, None),
    ],
)
def test_mid_move_a_timeout_is_a_timeout_and_the_rest_board_errors(
    name: str, kind: type[BoardError], hint: str | None
) -> None:
    error = ul_error(name, 8, "Message", "uldaq:// (dev): reading", opening=False)
    assert type(error) is kind
    assert error.exit_code == 1
    assert error.code == 8
    assert str(error).startswith(f"uldaq:// (dev): reading: Message ({name})")
    if hint is None:
        assert str(error) == f"uldaq:// (dev): reading: Message ({name})"
    else:
        assert f"({name}); {hint}" in str(error)


@pytest.mark.parametrize("name", ["DEAD_DEV", "DEV_NOT_FOUND", "USB_DEV_NO_PERMISSION", "INTERNAL"])
def test_at_open_every_code_is_a_board_open_error(name: str) -> None:
    error = ul_error(name, 3, "Message", "connecting", opening=True)
    assert type(error) is BoardOpenError
    assert error.exit_code == 2
    assert f"connecting: Message ({name})" in str(error)


def test_the_permission_hint_says_how_to_join_group_prctl() -> None:
    text = str(ul_error("USB_DEV_NO_PERMISSION", 4, "Insufficient", "connecting", opening=True))
    assert "sudo cp hal/udev/60-prctl.rules /etc/udev/rules.d/" in text
    assert "sudo usermod -aG prctl $USER" in text
