"""Speed of sweeps and of the command line.

- The same sweep (256 cases of 40 s at dt = 1 ms on the GBT-like model: 4 dither
  amplitudes x 4 tracking rates x 4 friction coefficients x 4 stiction ratios) on a
  local process pool of 1 worker and of 2 workers,
  both warmed first (each worker process loads the compiled simulator and the model
  once), timed alternately in the same run, best of 9; their ratio is the parallel
  speed-up. The two tables must be bitwise equal. The machine is shared: the 1-minute
  load average before and after is recorded with the figures.
- ``dither select`` started cold, in a new Python process, as a user would run it (the
  compiled kernels come from numba's disk cache after the first run ever).
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

TARGETS = {"speedup_2_vs_1": (">=", 1.7), "select_cold_s": ("<", 3.0)}

ROOT = Path(__file__).resolve().parents[1]


def _warm(parcel):
    """Load the simulator and the model in a worker (one short run) and linger so that
    each worker of the pool gets one of these tasks."""
    from toolkit import sweep as sw

    model = sw._unparcel(parcel)
    model.track(0.3e-3 * 3.141592653589793 / 180, duration=0.5, dt=1e-3)
    time.sleep(0.3)
    return os.getpid()


def _time_sweeps(model, grid, repeats: int = 9):
    """Best wall time of the sweep on a warmed pool of 1 and of 2 workers; the two are
    run alternately so that a change in the machine's load hits both alike."""
    from toolkit import sweep as sw

    parcel = sw._parcel(model, sw.model_fingerprint(model))
    times = {1: [], 2: []}
    tables = {}
    with ProcessPoolExecutor(max_workers=1) as one, ProcessPoolExecutor(max_workers=2) as two:
        pools = {1: one, 2: two}
        pids = {w: set(p.map(_warm, [parcel] * (2 * w))) for w, p in pools.items()}
        for _ in range(repeats):
            for w, pool in pools.items():
                t0 = time.perf_counter()
                tables[w] = sw.sweep(model, grid, executor=pool, progress=False)
                times[w].append(time.perf_counter() - t0)
    return times, tables, {w: len(p) for w, p in pids.items()}


def _cold(argv, repeats: int = 3):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        proc = subprocess.run([sys.executable, "-m", "toolkit", *argv], cwd=ROOT,
                              capture_output=True, text=True)
        times.append(time.perf_counter() - t0)
        if proc.returncode != 0:
            raise RuntimeError(f"dither {' '.join(argv)} failed: {proc.stderr.strip()}")
    return times


def run() -> dict:
    from toolkit.telescope import gbt
    from toolkit.units import DEG, MDEG

    model = gbt()
    grid = {"amplitude": [0.0, 0.1 * DEG, 0.18 * DEG, 0.25 * DEG],
            "rate": [0.1 * MDEG, 0.2 * MDEG, 0.3 * MDEG, 0.4 * MDEG],
            "mu": [0.0012, 0.0015, 0.0018, 0.002], "a": [1.2, 1.23, 1.27, 1.3]}
    load_before = os.getloadavg()[0]
    times, tables, pids = _time_sweeps(model, grid)
    t1, t2 = times[1], times[2]
    identical = tables[1].rows == tables[2].rows
    best1, best2 = min(t1), min(t2)
    cases = len(tables[1])
    print(f"sweep of {cases} cases x 40 s: 1 worker {best1:.3f} s, 2 workers {best2:.3f} s "
          f"(best of {len(t1)}); speed-up {best1 / best2:.2f}; tables identical: {identical}")
    sel = _cold(["select"])
    print(f"dither select cold: first {sel[0]:.2f} s, median {statistics.median(sel):.2f} s")
    return {
        "cases": cases,
        "case_duration_s": 40.0,
        "sweep_1_worker_s": best1,
        "sweep_2_workers_s": best2,
        "per_case_1_worker_ms": 1e3 * best1 / cases,
        "speedup_2_vs_1": best1 / best2,
        "worker_processes_used": pids[2],
        "tables_identical": identical,
        "select_cold_first_s": sel[0],
        "select_cold_s": statistics.median(sel),
        "load_average_1min_before": load_before,
        "load_average_1min_after": os.getloadavg()[0],
    }
