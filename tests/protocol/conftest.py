"""Fixtures shared by the serial bridge's tests (test_serialbridge*.py, the simulated AVR)."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from tests.protocol.serial_bridge_session import OPEN, Rig
from tests.protocol.simavr_board import Built, build


@pytest.fixture
def opened() -> Iterator[Rig]:
    rig = Rig(list(OPEN))
    yield rig
    rig.port.assert_done()


@pytest.fixture(scope="session")
def simavr_built(tmp_path_factory: pytest.TempPathFactory) -> Built:
    """The simulated board and the firmware, built once per session."""
    return build(tmp_path_factory.mktemp("simavr"))


@pytest.fixture(scope="session")
def simavr_built_v2(tmp_path_factory: pytest.TempPathFactory) -> Built:
    """The simulated board and the version 2 firmware (`make PROTOCOL=2`)."""
    return build(tmp_path_factory.mktemp("simavr-v2"), protocol=2)
