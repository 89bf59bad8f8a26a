"""What the registry answers about a URL without opening anything: its backend's
capabilities, also for a URL no backend here has (a record written elsewhere); and
that every backend in its table is bound to the one contract suite."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from prctl.boards import registry
from prctl.boards.backend import Capabilities
from prctl.records.summary import board_kind


@pytest.mark.parametrize(
    ("url", "simulated", "follows_clock"),
    [
        ("sim://?seed=1", True, True),
        ("SIM://", True, True),  # the scheme is read in any case, as it is opened
        ("uldaq://01ABCDEF", False, False),
        ("serial:///dev/ttyACM0", False, False),
    ],
)
def test_each_backend_says_what_its_boards_can_do(
    url: str, simulated: bool, follows_clock: bool
) -> None:
    caps = registry.capabilities(url)
    assert (caps.simulated, caps.follows_clock) == (simulated, follows_clock)
    assert board_kind(url) == ("simulated" if simulated else "REAL HARDWARE")


@pytest.mark.parametrize("url", ["pxi://slot3", "no scheme at all", ""])
def test_a_url_of_no_known_scheme_is_taken_for_hardware(url: str) -> None:
    assert registry.capabilities(url) == Capabilities()
    assert board_kind(url) == "REAL HARDWARE"


def test_only_the_simulator_follows_a_virtual_clock() -> None:
    assert registry.schemes_that(lambda caps: caps.follows_clock) == ["sim"]
    assert registry.schemes_that(lambda caps: not caps.simulated) == ["uldaq", "serial"]


def test_every_backend_in_the_table_is_bound_to_the_contract_suite() -> None:
    tests = Path(__file__).resolve().parents[1]
    bound: set[str] = set()
    for path in tests.rglob("*.py"):
        text = path.read_text()
        if "from tests.contract_suite import *" in text:
            bound.update(re.findall(r"backend=(prctl\.boards\.\w+)", text))
    assert bound == set(registry.BACKENDS.values())
