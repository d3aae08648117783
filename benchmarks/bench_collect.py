"""How long the test suite takes to answer before running anything: ``pytest
--collect-only -q tests``, in a fresh process, measured in the same run.

- ``collect_s``: the median wall time of three collections after a first one (which
  writes the bytecode and pytest's rewritten test modules, with
  ``PYTHONDONTWRITEBYTECODE`` unset as a developer's shell has it); ``collect_cpu_s``
  their median CPU time (user + system, the process and its children), which a loaded
  machine stretches less than the wall time; ``collect_first_s`` the first one;
- ``tests_collected``: how many tests the collection found;
- ``heavy_modules``: how many of the heavy libraries (python-control, scipy.signal,
  scipy.stats, scipy.integrate, matplotlib, sympy, mpmath, dask, distributed, numba,
  hypothesis, pypdf) the collecting process imported, and ``heavy_list`` which;
  ``import_floor_s``: a fresh process importing only pytest and numpy (the floor of
  any collection of these tests), wall time.

Target: ``collect_s < 5`` (an absolute bound: the suite's own answer time; read it
with the load recorded beside it).
"""

from __future__ import annotations

import json
import os
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

TARGETS = {"collect_s": ("<", 5.0)}

ROOT = Path(__file__).resolve().parents[1]
HEAVY = ("control", "scipy.signal", "scipy.stats", "scipy.integrate", "matplotlib",
         "sympy", "mpmath", "dask", "distributed", "numba", "hypothesis", "pypdf")

#: a collection in this process, then the heavy libraries it imported (JSON, last line)
_COLLECT = """
import json, sys
import pytest
class Count:
    n = 0
    def pytest_collection_finish(self, session):
        Count.n = len(session.items)
rc = pytest.main(["--collect-only", "-q", "-p", "no:cacheprovider", "tests"], plugins=[Count()])
heavy = sorted(h for h in sys.argv[1].split(",") if h in sys.modules)
print(json.dumps({"rc": int(rc), "tests": Count.n, "heavy": heavy}))
"""


def _collect() -> tuple[float, float, dict]:
    """Wall time, CPU time (the child's user + system) and the report of one collection."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    env["PYTHONPATH"] = str(ROOT)
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    out = subprocess.run([sys.executable, "-c", _COLLECT, ",".join(HEAVY)], cwd=ROOT,
                         env=env, capture_output=True, text=True, check=False)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    report = json.loads(out.stdout.strip().splitlines()[-1])
    if report["rc"] != 0:
        raise RuntimeError(f"collection failed (exit {report['rc']}): {out.stdout[-400:]}")
    return wall, cpu, report


def run() -> dict:
    figures: dict = {"load_average_1min_at_start": round(os.getloadavg()[0], 2)}
    first, _, _ = _collect()
    walls, cpus = [], []
    for _ in range(3):
        wall, cpu, report = _collect()
        walls.append(wall)
        cpus.append(cpu)
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-c", "import pytest, numpy"], check=True)
    figures.update(collect_first_s=round(first, 2),
                   collect_s=round(statistics.median(walls), 2),
                   collect_cpu_s=round(statistics.median(cpus), 2),
                   import_floor_s=round(time.perf_counter() - t0, 2),
                   tests_collected=report["tests"], heavy_modules=len(report["heavy"]),
                   heavy_list=", ".join(report["heavy"]))
    figures["load_average_1min_at_end"] = round(os.getloadavg()[0], 2)
    for k, v in figures.items():
        print(f"  {k}: {v}")
    return figures
