"""`prctl map --scheduler`: the same map from a Dask cluster of two worker processes.

The cluster is a `distributed.LocalCluster` on this machine (the extra `prctl[cluster]`,
installed with `.[dev]`); the map's chunks are sent to it and the table that comes back
must be the local run's, byte for byte.
"""

from __future__ import annotations

import importlib
from pathlib import Path
from typing import Any

import pytest

from prctl.map import sweep
from tests.unit.cli import prctl

#: not skipped when missing: `.[dev]` installs it, and a skip would hide a broken install
distributed: Any = importlib.import_module("distributed")


@pytest.mark.slow
def test_a_map_on_a_two_worker_cluster_equals_the_local_one(tmp_path: Path) -> None:
    args = ("map", "--rig", "prototype", "--board", "sim://?plant=prototype-tables")
    common = ("--mode", "feedforward", "--perturb", "theta.motor.Ts=±5%", "--samples", "6")
    side = "15"
    local = prctl(*args, *common, "--grid", side, "--out", tmp_path / "local", timeout=600)
    assert local.returncode == 0, local.stderr
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        assert len(cluster.workers) == 2
        remote = prctl(
            *args,
            *common,
            "--grid",
            side,
            "--scheduler",
            cluster.scheduler_address,
            "--out",
            tmp_path / "remote",
            timeout=600,
        )
    assert remote.returncode == 0, remote.stderr
    assert remote.stdout.splitlines()[0] == local.stdout.splitlines()[0]
    table = (tmp_path / "local" / "map.csv").read_text()
    assert (tmp_path / "remote" / "map.csv").read_text() == table
    # more than one chunk, so that the workers shared them and they came back in any order
    reachable = sum(",unreachable," not in line for line in table.splitlines()[1:])
    assert reachable * 7 > sweep.CHUNK_MOVES
