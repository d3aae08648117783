"""Collecting the suite loads none of the heavy libraries: python-control, scipy.signal,
scipy.stats, matplotlib, sympy and numba are imported by the tests that use them, when
they run (``tests/lazy.py``), so that ``pytest`` answers quickly and each test worker
collects quickly (``benchmarks/bench_collect.py`` measures the time). The collection runs
in a fresh interpreter, as ``pytest --collect-only`` does.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
HEAVY = ("control", "scipy.signal", "scipy.stats", "matplotlib", "sympy", "numba")

_CHILD = r"""
import json, sys
import pytest
class Count:
    n = 0
    def pytest_collection_finish(self, session):
        Count.n = len(session.items)
rc = pytest.main(["--collect-only", "-q", "-p", "no:cacheprovider", "tests"], plugins=[Count()])
print(json.dumps({"rc": int(rc), "tests": Count.n,
                  "loaded": [m for m in HEAVY if m in sys.modules]}))
""".replace("HEAVY", repr(HEAVY))


@pytest.mark.slow
def test_collecting_the_suite_imports_no_heavy_library():
    res = subprocess.run([sys.executable, "-c", _CHILD], cwd=ROOT, capture_output=True,
                         text=True, check=False, timeout=600)
    report = json.loads(res.stdout.strip().splitlines()[-1])
    assert report["rc"] == 0, res.stdout[-2000:]
    assert report["tests"] > 1000
    assert report["loaded"] == [], report["loaded"]


def test_the_modules_that_share_a_worker_are_one_xdist_group():
    """A module that derives (holds sympy or theory) is in the "derivations" group, one
    that sets ``ONE_WORKER`` in a group of its own, any other in none."""
    import types

    from tests.conftest import _group

    one = types.ModuleType("tests.fake_one")
    one.ONE_WORKER = True
    deriving = types.ModuleType("tests.fake_deriving")
    deriving.sp = types.ModuleType("sympy")  # a module named so: nothing is imported
    deriving.ONE_WORKER = True
    assert _group(one) == "tests.fake_one"
    assert _group(deriving) == "derivations"
    assert _group(types.ModuleType("tests.fake_plain")) is None
