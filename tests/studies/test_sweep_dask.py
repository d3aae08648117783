"""The same sweep on a real dask.distributed cluster (worker processes on loopback) and
on the local process pool gives bitwise equal tables."""

from __future__ import annotations

import pytest

from toolkit.cli import commands as cli
from toolkit.core.units import DEG, MDEG
from toolkit.models.telescope import gbt
from toolkit.studies import sweeps as sw
from toolkit.studies.sweeps import Table


@pytest.fixture(scope="module")
def distributed():
    """dask.distributed, imported when a test here runs, not when the suite is collected
    (the tests are skipped without it)."""
    return pytest.importorskip("dask.distributed")


RUN = {"duration": 6.0, "window": (4.0, 6.0)}  # the default step, as the CLI's
GRID = {"amplitude": [0.0, 0.18 * DEG], "rate": [0.1 * MDEG, 0.3 * MDEG],
        "mu": [0.0012, 0.002], "a": [1.2, 1.3]}


@pytest.mark.slow
def test_dask_local_cluster_equals_local_pool(tmp_path, distributed):
    model = gbt()
    local = sw.sweep(model, grid=GRID, workers=2, progress=False, **RUN)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=":0",
                                  local_directory=str(tmp_path)) as cluster, \
            distributed.Client(cluster) as client:
        assert len(client.scheduler_info()["workers"]) == 2
        on_dask = sw.sweep(model, grid=GRID, executor=client, progress=False, **RUN)
        # the command line on the same cluster, through its scheduler address
        out_csv = tmp_path / "dask.csv"
        status = cli.main(["sweep", "--amplitude", "0,0.18deg/s", "--rate", "0.1,0.3mdeg/s",
                           "--mu", "0.0012,0.002", "--a", "1.2,1.3", "--duration", "6s",
                           "--window", "4s", "6s", "--scheduler", cluster.scheduler_address,
                           "--no-progress", "--out", str(out_csv)])
        assert status == 0
        # the work ran in the cluster's worker processes, not here
        pids = client.run(lambda: __import__("os").getpid())
        assert len(set(pids.values())) == 2
    assert len(on_dask) == 16
    assert on_dask.rows == local.rows  # bitwise equal floats
    assert Table.from_csv(out_csv).rows == local.rows


def test_dask_config_names_settings_dask_knows(distributed):
    # every key of the sweeps' dask settings is one of dask.distributed's own (a
    # misspelt key would be accepted by dask.config.set and do nothing), and a cluster
    # started under them has them in its workers
    import dask

    defaults = dask.config.defaults
    for key in sw.DASK_CONFIG:
        node = {}
        for d in defaults:
            node = d
            for part in key.split("."):
                if not isinstance(node, dict) or part not in node:
                    node = None
                    break
                node = node[part]
            if node is not None:
                break
        assert node is not None, f"{key} is not a dask setting"
    with dask.config.set(sw.DASK_CONFIG), distributed.LocalCluster(
            n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1",
            dashboard_address=":0") as cluster, distributed.Client(cluster) as client:
        seen = client.run(lambda: dask.config.get("distributed.worker.profile.enabled"))
    assert list(seen.values()) == [False]
