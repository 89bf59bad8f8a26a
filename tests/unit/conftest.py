"""Fixtures shared by the unit tests of a move (test_runner_move*.py)."""

from __future__ import annotations

import pytest

from prctl.config import RigConfig, load_rig


@pytest.fixture(scope="module")
def rig() -> RigConfig:
    return load_rig("prototype")
