"""hal/udev/60-prctl.rules, evaluated on example devices by a small matcher of udev's syntax.

There is no udevadm in CI, so the rules are parsed here: `KEY==glob` matches, `KEY="x"`
assigns; a rule whose matches all hold applies its assignments (udev(7)).
"""

from __future__ import annotations

import fnmatch
import re
from pathlib import Path

import pytest

RULES = Path(__file__).parents[2] / "hal" / "udev" / "60-prctl.rules"
PAIR = re.compile(r'\s*([A-Z]+(?:\{[^}]+\})?)\s*(==|!=|=|\+=|:=)\s*"([^"]*)"\s*(?:,|$)')


def parse(text: str) -> list[list[tuple[str, str, str]]]:
    rules = []
    for line in text.splitlines():
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        pairs = PAIR.findall(line)
        assert "".join(f'{k}{op}"{v}"' for k, op, v in pairs) == re.sub(r"\s*,\s*|\s+", "", line), (
            f"cannot read rule: {line}"
        )
        rules.append(pairs)
    return rules


def apply(device: dict[str, str]) -> dict[str, str]:
    assigned: dict[str, str] = {}
    for rule in parse(RULES.read_text()):
        matches = [(k, v) for k, op, v in rule if op == "=="]
        if all(fnmatch.fnmatchcase(device.get(k, ""), v) for k, v in matches):
            assigned.update({k: v for k, op, v in rule if op == "="})
    return assigned


GROUP = {"MODE": "0660", "GROUP": "prctl"}


@pytest.mark.parametrize(
    ("device", "assigned"),
    [
        ({"SUBSYSTEM": "usb", "ATTR{idVendor}": "09db", "ATTR{idProduct}": "0112"}, GROUP),
        ({"SUBSYSTEM": "usb", "ATTR{idVendor}": "09db", "ATTR{idProduct}": "013d"}, GROUP),
        ({"SUBSYSTEM": "usb", "ATTR{idVendor}": "046d", "ATTR{idProduct}": "c52b"}, {}),
        ({"SUBSYSTEM": "tty", "KERNEL": "ttyACM0"}, GROUP),
        ({"SUBSYSTEM": "tty", "KERNEL": "ttyUSB12"}, GROUP),
        ({"SUBSYSTEM": "tty", "KERNEL": "ttyS0"}, {}),
        ({"SUBSYSTEM": "tty", "KERNEL": "tty1"}, {}),
    ],
)
def test_group_prctl_gets_mcc_devices_and_usb_serial_bridges_only(
    device: dict[str, str], assigned: dict[str, str]
) -> None:
    assert apply(device) == assigned


def test_the_matcher_reads_every_rule() -> None:
    assert len(parse(RULES.read_text())) == 3
