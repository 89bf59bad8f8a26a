"""Fixtures of the libuldaq double's tests: the library built once, a log file per test."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.doubles.libuldaq import harness


@pytest.fixture(scope="module", autouse=True)
def lib_dir() -> Path:
    # Builds for real: without cc this fails, it does not skip.
    return harness.build()


@pytest.fixture
def log(tmp_path: Path) -> Path:
    return tmp_path / "uldaq.log"
