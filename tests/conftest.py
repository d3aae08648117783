"""Fixtures shared by the test modules: the GBT-like model and its chosen dither.

Session scope: each test process (one per pytest-xdist worker) builds them once and
hands the same objects to every module; nothing crosses a process boundary, so whether
they pickle does not matter. The tests only read them (the model keeps its parameters in
a read-only mapping; the design is a frozen dataclass).

One BLAS thread per test process, set here so that ``pytest tests`` needs no prepared
environment: the matrices are small, and two test workers (or the simulator's batch
threads) already use both cores. OpenBLAS and MKL read their thread count when they are
loaded, so the variables are set before anything here imports numpy; pytest and its
plugins (hypothesis, xdist) do not import numpy before this file, and the pytest-xdist
workers, started afterwards, inherit the variables. A count set by the user is kept.
Should numpy be loaded already (a plugin that imports it), the limit is applied to the
loaded libraries through ``threadpoolctl`` instead.
"""

from __future__ import annotations

import gc
import os
import sys
import types

# the BLAS thread variables: when the user set one, none is touched
if not any(os.environ.get(v) for v in ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
                                       "OMP_NUM_THREADS")):
    os.environ.update(OPENBLAS_NUM_THREADS="1", MKL_NUM_THREADS="1")
    if "numpy" in sys.modules:  # loaded before this file: too late for the variables
        from threadpoolctl import threadpool_limits

        _BLAS_LIMIT = threadpool_limits(limits=1, user_api="blas")  # the whole session

# figures are drawn off screen, by every test process (the workers inherit it): the
# variable, read when matplotlib is first imported, instead of ``matplotlib.use("Agg")``
# at the top of the test modules, so that collecting them does not import matplotlib
os.environ["MPLBACKEND"] = "Agg"

import pytest  # noqa: E402

from toolkit.core.units import MDEG  # noqa: E402

#: tracking rate of the paper's results (section IV), azimuth, rad/s
GBT_RATE = 0.3 * MDEG


@pytest.fixture(scope="session")
def model():
    """The GBT-like model, ``toolkit.models.telescope.gbt()`` with its defaults."""
    from toolkit.models.telescope import gbt

    return gbt()


@pytest.fixture(scope="session")
def design(model):
    """``toolkit.design.selection.select_dither(model, rate=GBT_RATE)`` (``design.rate`` holds
    it)."""
    from toolkit.design.selection import select_dither

    return select_dither(model, rate=GBT_RATE)


@pytest.fixture(scope="session", autouse=True)
def _cache_key(tmp_path_factory):
    """The cache records the tests write are signed with a key of the test session
    (``DITHER_TOOLKIT_KEY_FILE``), never with the user's in ``~/.config``."""
    name = "DITHER_TOOLKIT_KEY_FILE"
    before = os.environ.get(name)
    os.environ[name] = str(tmp_path_factory.mktemp("config") / "cache.key")
    yield
    if before is None:
        os.environ.pop(name, None)
    else:
        os.environ[name] = before


#: the top-level packages whose users derive with sympy (the theory's derivations are
#: cached per process: about 10 s when a process needs them all)
_DERIVING = ("sympy", "theory")


def _derives(module) -> bool:
    """Whether the test module imports sympy or a module of ``theory/`` (a lazy stand-in
    of :mod:`tests.lazy` counts: it is a module of that name)."""
    return any(isinstance(value, types.ModuleType)
               and value.__name__.split(".")[0] in _DERIVING for value in vars(module).values())


def _group(module) -> str | None:
    """The pytest-xdist group of a test module's tests: "derivations" for the modules
    that derive with sympy, the module's name for one that says ``ONE_WORKER`` (a module
    fixture that costs seconds: its tests on two workers would build it twice), else
    None."""
    if _derives(module):
        return "derivations"
    return module.__name__ if getattr(module, "ONE_WORKER", False) else None


def pytest_collection_modifyitems(config, items):
    """The tests of the modules that derive with sympy share one pytest-xdist group
    (``make test`` distributes with ``--dist loadgroup``): one worker derives the theory
    once, where two would each spend the same seconds on it; so do the tests of each
    module that sets ``ONE_WORKER`` (its module fixture built once). Without xdist (``-p
    no:xdist``, which also leaves its mark unregistered) nothing is marked."""
    if not config.pluginmanager.hasplugin("xdist"):
        return
    seen: dict = {}
    for item in items:
        module = getattr(item, "module", None)
        if module is None:
            continue
        if module not in seen:
            seen[module] = _group(module)
        if seen[module] is not None:
            item.add_marker(pytest.mark.xdist_group(seen[module]))


def pytest_collection_finish(session):
    """The collected modules' objects live until the session ends: frozen, the garbage
    collector no longer walks them (in every full collection of the run and in pytest's
    collections at its end)."""
    gc.freeze()
