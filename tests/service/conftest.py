"""A live service shared by the tests of a module (starting one takes about a second)."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from tests.service.live import Service


@pytest.fixture(scope="module")
def service(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Service]:
    # As the unit runs it: the loop at SCHED_FIFO (where the test may not, the runner
    # records the refusal and runs without).
    live = Service(tmp_path_factory.mktemp("svc"), "--rt-priority", "10")
    live.wait_ready()
    yield live
    code = live.stop()
    assert code == 0, live.output()
