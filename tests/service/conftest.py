"""A live service shared by the tests of a module (starting one takes about a second)."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from tests.service.live import Service


@pytest.fixture(scope="module")
def service(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Service]:
    live = Service(tmp_path_factory.mktemp("svc"))
    live.wait_ready()
    yield live
    code = live.stop()
    assert code == 0, live.output()
