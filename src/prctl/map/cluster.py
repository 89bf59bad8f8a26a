"""`--scheduler tcp://HOST:PORT`: a sweep's chunks played on a `dask.distributed` cluster.

Each chunk (`sweep.Chunk`) is complete in itself, so a worker needs prctl installed and
nothing else; the results come back in any order and are put back in the sweep's, so
the map is the one the local run makes. Dask is the optional extra `prctl[cluster]`,
imported only here.
"""

from __future__ import annotations

import importlib
from collections.abc import Iterator
from typing import Any

from prctl.errors import ConfigError, DriverMissingError
from prctl.map.simulate import Played
from prctl.map.sweep import Chunk, Executor, play_chunk

INSTALL_HINT = "pip install 'prctl[cluster]' (Dask's distributed scheduler)"
#: how long to wait for the scheduler to answer
CONNECT_TIMEOUT_S = 10.0


def dask_executor(address: str) -> Executor:
    """An executor sending the chunks to the scheduler at `address`."""
    if not address.startswith(("tcp://", "tls://", "inproc://")):
        raise ConfigError(
            f"--scheduler takes a Dask scheduler's address (tcp://HOST:PORT), got {address!r}",
            key="--scheduler",
        )
    try:
        # as a module of unknown type: it is optional, so not there for every type check
        distributed: Any = importlib.import_module("distributed")
    except ImportError:
        raise DriverMissingError(
            "--scheduler needs Dask, which is not installed", hint=INSTALL_HINT
        ) from None

    def run(chunks: list[Chunk]) -> Iterator[tuple[int, Played]]:
        try:
            client = distributed.Client(address, timeout=CONNECT_TIMEOUT_S)
        except (OSError, TimeoutError) as exc:
            raise ConfigError(
                f"cannot reach the Dask scheduler at {address} ({exc}); start one with "
                "`dask scheduler` and its workers with `dask worker ADDRESS`",
                key="--scheduler",
            ) from None
        with client:
            futures = client.map(play_chunk, chunks, pure=False)
            index = {future.key: i for i, future in enumerate(futures)}
            for future in distributed.as_completed(futures):
                yield index[future.key], future.result()

    return run
