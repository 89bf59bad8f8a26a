"""Fixtures shared by every test directory."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, settings

from tests.sim.runs import PATIENT, prototype_variant
from tests.synthrun import MakeRun, synthesise_run

# A shared, loaded machine makes an example now and then far slower than its replay,
# which a deadline calls flaky: the properties are checked here, their speed in
# scripts/bench_*.py (and, with a margin, in the tests that time a refusal).
settings.register_profile(
    "shared-machine", deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
settings.load_profile("shared-machine")


@pytest.fixture
def make_run(tmp_path: Path) -> MakeRun:
    """A factory of synthetic run directories (tests/synthrun.py) under tmp_path."""
    count = iter(range(1000))

    def make(**options: Any) -> Path:
        return synthesise_run(tmp_path / f"run-{next(count)}", **options)

    return make


@pytest.fixture(scope="session")
def patient_rig(tmp_path_factory: pytest.TempPathFactory) -> str:
    """The prototype rig that rides out a loaded machine's stalls (tests.sim.runs.PATIENT)."""
    return str(prototype_variant(tmp_path_factory.mktemp("rig") / "patient.toml", PATIENT))
