"""Fixtures shared by the serial bridge's tests (test_serialbridge*.py)."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from tests.protocol.serial_bridge_session import OPEN, Rig


@pytest.fixture
def opened() -> Iterator[Rig]:
    rig = Rig(list(OPEN))
    yield rig
    rig.port.assert_done()
