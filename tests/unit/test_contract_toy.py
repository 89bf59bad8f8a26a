"""The throwaway `toy://` backend (tests/unit/toy_backend.py), registered from here alone,
keeps the board contract (tests/contract_suite.py) like the shipped backends."""

from __future__ import annotations

import pytest

from prctl.boards import registry
from prctl.config import load_rig
from tests.contract_suite import *  # noqa: F403
from tests.contract_suite import BoardFactory
from tests.sim.test_contract_sim import applied, loopback_tolerance
from tests.unit import toy_backend


@pytest.fixture
def board_factory(monkeypatch: pytest.MonkeyPatch) -> BoardFactory:
    monkeypatch.setitem(registry.BACKENDS, "toy", toy_backend.__name__)
    rig = load_rig("prototype")
    return BoardFactory(
        url="toy://?start=0.05",
        backend=toy_backend,
        rig=rig,
        refused_url="toy://?start=9",
        applied=applied,
        tolerance_v=loopback_tolerance(rig),
    )
