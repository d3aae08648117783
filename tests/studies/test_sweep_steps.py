"""The sweep's steps: the default step of each dithered case is worked out in this
process before any case runs, once per distinct dither, rate and friction (rule 1 of
toolkit.simulation.steps: no analysis), whatever executor runs the cases, and gives the
same steps and table on every executor."""

from __future__ import annotations

import os
import warnings
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor

import pytest

from toolkit.core.units import DEG, MDEG
from toolkit.friction.dither import Dither
from toolkit.models.telescope import from_toml
from toolkit.simulation.steps import StepWarning, resolving_step
from toolkit.studies import executors, runs
from toolkit.studies import sweeps as sw

RUN = {"duration": 0.5, "window": (0.25, 0.5), "progress": False}
#: 12 distinct dithered steps and 6 undithered cases
GRID = {"amplitude": [0.0, 0.1 * DEG, 0.18 * DEG], "rate": [0.1 * MDEG, 0.2 * MDEG, 0.3 * MDEG],
        "mu": [0.0012, 0.002]}
N_KEYS = 12


@pytest.fixture(scope="module")
def axis34(tmp_path_factory):
    """The 34-m class axis of tests/example_axes.py (not the built-in model)."""
    from tests.example_axes import AXIS_34M

    path = tmp_path_factory.mktemp("axis") / "axis34.toml"
    path.write_text(AXIS_34M)
    return from_toml(path)


@pytest.fixture
def client_steps(monkeypatch):
    """The resolving steps worked out in this process (a forked worker appends to its
    own copy of the list, which is not this one)."""
    here = os.getpid()
    calls = []
    original = runs.resolving_step

    def counted(*args, **kwargs):
        if os.getpid() == here:
            calls.append(args)
        return original(*args, **kwargs)

    monkeypatch.setattr(runs, "resolving_step", counted)
    return calls


def _recording_step(path):
    """A :func:`toolkit.studies.runs.dithered_step` that appends the pid of the process it
    runs in to ``path`` (the pool forks this process, so its workers have it too)."""
    original = runs.dithered_step

    def step(model, case):
        with open(path, "a") as fh:
            fh.write(f"{os.getpid()}\n")
        return original(model, case=case)

    return step


def test_the_steps_are_worked_out_here_once_per_key(axis34, client_steps, monkeypatch,
                                                    tmp_path):
    pids = tmp_path / "pids"
    monkeypatch.setattr(runs, "dithered_step", _recording_step(pids))
    pool = sw.sweep(axis34, grid=GRID, workers=2, **RUN)
    # each distinct step once, all in this process, none in the pool's workers
    assert [int(line) for line in pids.read_text().split()] == [os.getpid()] * N_KEYS
    assert len(client_steps) == N_KEYS
    pids.unlink()
    here = sw.sweep(axis34, grid=GRID, workers=1, **RUN)
    assert [int(line) for line in pids.read_text().split()] == [os.getpid()] * N_KEYS
    assert pool.rows == here.rows  # bitwise: the same steps, the same runs
    for row in pool:
        if row["amplitude"] == 0.0:
            assert row["dt"] == resolving_step()[0]
            continue
        law = sw.friction_for(axis34, mu=row["mu"], a=row["a"], vc=row["vc"])
        need = resolving_step(axis34.plant, law,
                              inputs={"rate": row["rate"],
                                      "dither": Dither(row["amplitude"], 30.0)})
        assert row["dt"] == need[0]


class _Recording(ThreadPoolExecutor):
    """Two threads that record the name of every function submitted to them."""

    def __init__(self):
        super().__init__(max_workers=2)
        self.submitted = []

    def submit(self, fn, /, *args, **kwargs):
        self.submitted.append(fn.__name__)
        return super().submit(fn, *args, **kwargs)


def test_the_executor_runs_the_cases_only_and_a_cached_sweep_nothing(axis34, tmp_path):
    first = _Recording()
    table = sw.sweep(axis34, grid=GRID, executor=first, cache_dir=tmp_path, **RUN)
    assert set(first.submitted) == {"run_chunk"}
    again = _Recording()
    cached = sw.sweep(axis34, grid=GRID, executor=again, cache_dir=tmp_path, **RUN)
    assert again.submitted == []  # the keys need the steps, worked out here; no run
    assert cached.rows == table.rows
    for ex in (first, again):
        ex.shutdown()


class _Shutdowns(ProcessPoolExecutor):
    """The default pool, counting its shutdowns."""

    count = 0

    def shutdown(self, *args, **kwargs):
        type(self).count += 1
        super().shutdown(*args, **kwargs)


def _failing_step(model, case):
    raise RuntimeError("step failed")


def test_a_failed_step_surfaces_and_the_pool_shuts_down_once(axis34, monkeypatch):
    monkeypatch.setattr(executors, "ProcessPoolExecutor", _Shutdowns)
    monkeypatch.setattr(runs, "dithered_step", _failing_step)
    _Shutdowns.count = 0
    with pytest.raises(RuntimeError, match="step failed"):
        sw.sweep(axis34, grid=GRID, workers=2, **RUN)
    assert _Shutdowns.count == 1


def test_a_given_step_warns_once_at_the_callers_line(axis34):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", StepWarning)
        table = sw.sweep(axis34, grid=GRID, workers=2, dt=1e-3, **RUN)
    steps = [w for w in caught if issubclass(w.category, StepWarning)]
    assert len(steps) == 1 and steps[0].filename == __file__
    # it names the shortest step any case needs
    shortest = min(row["dt"] for row in sw.sweep(axis34, grid=GRID, workers=1, **RUN))
    assert f"needs dt <= {shortest:.4g} s" in str(steps[0].message)
    assert all(dt == 1e-3 for dt in table["dt"])


@pytest.mark.slow
def test_a_dask_cluster_gets_the_steps_worked_out_here(axis34, client_steps, tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=":0",
                                  local_directory=str(tmp_path)) as cluster, \
            distributed.Client(cluster) as client:
        on_dask = sw.sweep(axis34, grid=GRID, executor=client, **RUN)
    assert len(client_steps) == N_KEYS
    assert on_dask.rows == sw.sweep(axis34, grid=GRID, workers=1, **RUN).rows
