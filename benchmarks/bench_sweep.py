"""Speed of sweeps and of the command line.

- The same sweep (256 cases of 40 s at dt = 1 ms on the GBT-like model: 4 dither
  amplitudes x 4 tracking rates x 4 friction coefficients x 4 stiction ratios) on a
  local process pool of 1 worker and of 2 workers, both warmed first (each worker
  process loads the compiled simulator and the model once), timed alternately, in
  pairs seconds apart. The speed of this virtual machine drifts by up to 2 x over
  minutes, so the parallel speed-up is the median over pairs of the ratio of the pair's
  two times (the ratio of the best times is recorded too). The tables must be bitwise
  equal.
- The dask executor: a sweep of 64 short undithered cases (40 s at 1 ms, about 10 ms
  each: 4 tracking rates x 4 friction coefficients x 4 stiction ratios) on the local
  process pool of 1 worker, on a ``dask.distributed.LocalCluster`` of 1 worker
  process, the same with the nanny's ``MALLOC_TRIM_THRESHOLD_=65536`` removed from the
  worker's environment, and a cluster of 2 workers, all warmed first and timed in
  interleaved rounds (medians). Short cases make the overhead visible:
  ``dask_overhead_per_case_ms`` is (dask 1 worker - pool 1 worker) / cases; a case
  runs through the window statistics of the compiled loop and allocates nothing that
  grows with its length, so the malloc setting should not matter (``dask_trim_ratio``
  = with / without it). The same clusters' 2 vs 1 worker ratio on this 0.3 s sweep is
  recorded as ``dask_short_speedup_2_vs_1``, not judged: a sweep that short is mostly
  the fixed costs of a sweep (the client, scheduler and nannies share the two cores
  with the workers). The speed-up target, ``dask_speedup_2_vs_1``, is per-sweep
  throughput on a realistic sweep: 64 cases of the pool benchmark's kind (4 dither
  amplitudes including none x 4 tracking rates x 4 friction coefficients, 40 s at the
  default resolving step), 1 and 2 workers alternately in pairs, with the CPU of the
  other processes measured as for the pool (the clusters' workers and nannies count
  as ours), the median ratio over the quiet pairs when 5 exist (up to
  ``BENCH_DASK_PAIRS``, default 12, pairs are run). These clusters (and those of the
  overhead comparison) start with the settings the documentation gives for sweeps,
  :data:`toolkit.studies.executors.DASK_CONFIG` (dask's profiler off, its health tick and memory
  and system polls slowed); the same pairs on clusters with dask's default settings
  give ``dask_default_speedup_2_vs_1``, recorded, not judged.
- ``dither select`` started cold, in a new Python process, as a user would run it (the
  compiled kernels come from numba's disk cache after the first run ever), median of 3
  quiet runs (same rule as below).

The machine is shared with other work, and a sweep on 2 workers cannot be 2 x faster
while something else holds one of the 2 cores. So for every timed sweep the CPU time
used by *other* processes meanwhile is measured (``/proc/stat`` less this process and
its workers, Linux), and the speed-up is taken over the pairs during which the others
used less than ``QUIET`` of a core; the pairs are repeated (up to ``MAX_PAIRS``) until
``WANT_QUIET`` such pairs exist. The figures say how many pairs were quiet and how busy
the others were; with too few quiet pairs the speed-up is over all pairs and
``quiet_runs_used`` is False.
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

# the cold start of ``dither select`` is bounded as a ratio to ``import control`` by
# benchmarks/bench_startup.py; recorded here, not judged
TARGETS = {"speedup_2_vs_1": (">=", 1.7),
           "dask_overhead_per_case_ms": ("<", 2.0), "dask_speedup_2_vs_1": (">=", 1.8)}

ROOT = Path(__file__).resolve().parents[1]
QUIET = 0.1  #: largest CPU use of other processes (cores) for a run to count as quiet
WANT_QUIET = 5  #: quiet runs wanted of each pool size
#: most alternations (1 worker, 2 workers) tried (``BENCH_SWEEP_MAX_PAIRS`` overrides it,
#: for a shorter run on a busy machine; ``pairs_run`` records how many ran)
MAX_PAIRS = int(os.environ.get("BENCH_SWEEP_MAX_PAIRS", "30"))
_TICK = os.sysconf("SC_CLK_TCK")


def _warm(parcel):
    """Load the simulator and the model in a worker (one short run) and linger so that
    each worker of the pool gets one of these tasks."""
    from toolkit.studies import runs

    model = runs.unpack_model(parcel)
    model.track(0.3e-3 * 3.141592653589793 / 180, duration=0.5, dt=1e-3)
    time.sleep(0.3)
    return os.getpid()


def _busy_ticks() -> int:
    """CPU ticks spent busy by the whole machine so far (all cores)."""
    with open("/proc/stat") as fh:
        fields = [int(x) for x in fh.readline().split()[1:]]
    idle = fields[3] + (fields[4] if len(fields) > 4 else 0)
    return sum(fields[:8]) - idle


def _own_ticks(pids) -> int:
    """CPU ticks (user + system) used so far by the given processes."""
    total = 0
    for pid in pids:
        try:
            with open(f"/proc/{pid}/stat") as fh:
                parts = fh.read().rsplit(")", 1)[1].split()
            total += int(parts[11]) + int(parts[12])
        except (FileNotFoundError, ProcessLookupError, IndexError):
            pass
    return total


def _timed_sweep(model, grid, executor, ours, **kw):
    """(wall s, CPU of other processes in cores, table) of one sweep on ``executor``;
    ``ours`` are the pids of this process and of the executor's workers."""
    from toolkit.studies import sweeps as sw

    b0, o0 = _busy_ticks(), _own_ticks(ours)
    t0 = time.perf_counter()
    table = sw.sweep(model, grid=grid, executor=executor, progress=False, **kw)
    wall = time.perf_counter() - t0
    other = (_busy_ticks() - b0 - (_own_ticks(ours) - o0)) / _TICK / wall
    return wall, max(other, 0.0), table


def _quiet_pairs(one, two) -> int:
    """How many (1 worker, 2 workers) pairs of runs ran while the others were quiet."""
    return sum(a[1] < QUIET and b[1] < QUIET for a, b in zip(one, two, strict=True))


def _pair_speedup(one, two, want: int) -> dict:
    """The median over pairs of (1 worker / 2 workers), over the quiet pairs when there
    are ``want`` of them (the speed of this machine drifts over minutes, so each ratio is
    of two runs seconds apart)."""
    n_quiet = _quiet_pairs(one, two)
    use_quiet = n_quiet >= want
    pairs = [a[0] / b[0] for a, b in zip(one, two, strict=True)
             if not use_quiet or (a[1] < QUIET and b[1] < QUIET)]
    return {"speedup": statistics.median(pairs), "pairs": pairs, "quiet_used": use_quiet,
            "quiet_pairs": n_quiet}


def _time_sweeps(model, grid):
    from toolkit.studies import runs
    from toolkit.studies import sweeps as sw

    parcel = runs.pack_model(model, fingerprint=sw.model_fingerprint(model))
    runs = {1: [], 2: []}  # (wall s, CPU of other processes in cores)
    tables = {}
    with ProcessPoolExecutor(max_workers=1) as one, ProcessPoolExecutor(max_workers=2) as two:
        pools = {1: one, 2: two}
        pids = {w: set(p.map(_warm, [parcel] * (2 * w))) for w, p in pools.items()}
        ours = {w: [os.getpid(), *pids[w]] for w in pools}
        for _ in range(MAX_PAIRS):
            for w, pool in pools.items():
                *run, tables[w] = _timed_sweep(model, grid, pool, ours[w])
                runs[w].append(tuple(run))
            if _quiet_pairs(runs[1], runs[2]) >= WANT_QUIET:
                break
    return runs, tables, {w: len(p) for w, p in pids.items()}


DASK_ROUNDS = 7  #: interleaved rounds of the dask overhead comparison
#: most (1 worker, 2 workers) pairs of the dask speed-up, and the quiet ones wanted
DASK_PAIRS = int(os.environ.get("BENCH_DASK_PAIRS", "12"))
DASK_WANT_QUIET = 5


def _dask_sweeps(model, grid, real_grid) -> dict:
    """Median wall times of one sweep on the pool and on dask clusters, and the speed-up
    of 2 dask workers on a sweep of realistic cases, with the sweeps' dask settings
    (:data:`toolkit.studies.executors.DASK_CONFIG`) and with dask's defaults (see above)."""
    import dask
    from distributed import Client, LocalCluster

    from toolkit.studies import runs
    from toolkit.studies import sweeps as sw

    parcel = runs.pack_model(model, fingerprint=sw.model_fingerprint(model))
    times: dict[str, list] = {"pool_1": [], "dask_1": [], "dask_1_no_trim": [], "dask_2": []}
    # The nanny writes its pre-spawn variables into this process's environment
    # (os.environ.update) before it spawns a worker, and later workers inherit them: the
    # cluster without the malloc setting is started first, from a clean environment.
    os.environ.pop("MALLOC_TRIM_THRESHOLD_", None)
    no_trim = {"distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None}
    with dask.config.set({**sw.DASK_CONFIG, **no_trim}):
        c1n = LocalCluster(n_workers=1, **_DASK_KW)
    with dask.config.set(sw.DASK_CONFIG), c1n, Client(c1n) as d1n, \
            ProcessPoolExecutor(max_workers=1) as pool, \
            LocalCluster(n_workers=1, **_DASK_KW) as c1, Client(c1) as d1, \
            LocalCluster(n_workers=2, **_DASK_KW) as c2, Client(c2) as d2:
        execs = {"pool_1": pool, "dask_1": d1, "dask_1_no_trim": d1n, "dask_2": d2}
        trim = {k: c.run(lambda: __import__("os").environ.get("MALLOC_TRIM_THRESHOLD_"))
                for k, c in (("dask_1", d1), ("dask_1_no_trim", d1n))}
        list(pool.map(_warm, [parcel]))
        for c in (d1, d1n, d2):
            c.run(_warm, parcel)
        tables = {}
        for _ in range(DASK_ROUNDS):
            for name, ex in execs.items():
                t0 = time.perf_counter()
                tables[name] = sw.sweep(model, grid=grid, executor=ex, progress=False,
                                        dt=1e-3)
                times[name].append(time.perf_counter() - t0)
    cases = len(tables["pool_1"])
    med = {k: statistics.median(v) for k, v in times.items()}
    ratios = [a / b for a, b in zip(times["dask_1"], times["dask_2"], strict=True)]
    figures = {
        "dask_cases": cases,
        "dask_pool_1_worker_s": med["pool_1"],
        "dask_1_worker_s": med["dask_1"],
        "dask_1_worker_no_trim_s": med["dask_1_no_trim"],
        "dask_2_workers_s": med["dask_2"],
        "dask_overhead_per_case_ms": 1e3 * (med["dask_1"] - med["pool_1"]) / cases,
        "dask_trim_ratio": med["dask_1"] / med["dask_1_no_trim"],
        "dask_short_speedup_2_vs_1": statistics.median(ratios),
        "dask_short_speedup_rounds_min": min(ratios),
        "dask_short_speedup_rounds_max": max(ratios),
        "dask_worker_malloc_trim": str(trim),
        "dask_tables_identical": all(t.rows == tables["pool_1"].rows for t in tables.values()),
    }
    # the speed-up on realistic cases: with the sweeps' settings (the target), then with
    # dask's defaults (recorded), each pair of clusters on its own
    with dask.config.set(sw.DASK_CONFIG):
        figures.update(_dask_real_pairs(model, real_grid, parcel, "dask"))
    figures.update(_dask_real_pairs(model, real_grid, parcel, "dask_default"))
    return figures


#: the benchmark's LocalClusters: one thread per worker process, the HTTP server on any
#: free port (8787 may be taken)
_DASK_KW = {"threads_per_worker": 1, "processes": True, "host": "127.0.0.1",
            "dashboard_address": ":0"}


def _dask_real_pairs(model, real_grid, parcel, prefix: str) -> dict:
    """1 and 2 dask workers alternately on ``real_grid``, in pairs (under the dask
    configuration in force), with the CPU of the other processes measured."""
    from distributed import Client, LocalCluster

    with LocalCluster(n_workers=1, **_DASK_KW) as c1, Client(c1) as d1, \
            LocalCluster(n_workers=2, **_DASK_KW) as c2, Client(c2) as d2:
        for c in (d1, d2):
            c.run(_warm, parcel)
        execs = {1: d1, 2: d2}
        # this process (client, scheduler and the nannies of a LocalCluster) and the
        # workers count as ours
        ours = {w: [os.getpid(), *c.run(os.getpid).values(), *c.run(os.getppid).values()]
                for w, c in execs.items()}
        real = {1: [], 2: []}
        tables = {}
        for _ in range(DASK_PAIRS):
            for w in real:
                *run, tables[w] = _timed_sweep(model, real_grid, execs[w], ours[w])
                real[w].append(tuple(run))
            if _quiet_pairs(real[1], real[2]) >= DASK_WANT_QUIET:
                break
    sp = _pair_speedup(real[1], real[2], DASK_WANT_QUIET)
    busy = [o for r in real.values() for _, o in r]
    p = prefix
    out = {
        f"{p}_speedup_2_vs_1": sp["speedup"],
        f"{p}_speedup_pairs_min": min(sp["pairs"]),
        f"{p}_speedup_pairs_max": max(sp["pairs"]),
        f"{p}_real_1_worker_s": min(t for t, _ in real[1]),
        f"{p}_real_2_workers_s": min(t for t, _ in real[2]),
        f"{p}_quiet_runs_used": sp["quiet_used"],
        f"{p}_quiet_pairs": sp["quiet_pairs"],
        f"{p}_pairs_used": len(sp["pairs"]),
        f"{p}_pairs_run": len(real[1]),
        f"{p}_other_processes_cores_median": statistics.median(busy),
        f"{p}_real_tables_identical": tables[1].rows == tables[2].rows,
        f"{p}_real_cases": len(tables[1]),
    }
    return out


def _cold(argv, want: int = 3, most: int = 10):
    """Wall times of ``dither <argv>`` in a fresh process, with the CPU that other
    processes used meanwhile (cores); repeated until ``want`` quiet runs or ``most``."""
    import resource

    runs = []
    for _ in range(most):
        b0 = _busy_ticks()
        c0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        proc = subprocess.run([sys.executable, "-m", "toolkit", *argv], cwd=ROOT,
                              capture_output=True, text=True)
        wall = time.perf_counter() - t0
        c1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        child = (c1.ru_utime - c0.ru_utime) + (c1.ru_stime - c0.ru_stime)
        other = ((_busy_ticks() - b0) / _TICK - child) / wall
        if proc.returncode != 0:
            raise RuntimeError(f"dither {' '.join(argv)} failed: {proc.stderr.strip()}")
        runs.append((wall, max(other, 0.0)))
        if sum(o < QUIET for _, o in runs) >= want:
            break
    return runs


def _import_time(module: str) -> float:
    """Wall time of ``import module`` in a fresh interpreter, less an empty start."""
    def once(code):
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-c", code], check=True)
        return time.perf_counter() - t0

    return min(once(f"import {module}") for _ in range(3)) - min(once("") for _ in range(3))


def run_dask() -> dict:
    """The dask comparison alone (``python -c "from benchmarks.bench_sweep import
    run_dask; print(run_dask())"``)."""
    from toolkit.core.units import MDEG
    from toolkit.models.telescope import gbt

    grid = {"rate": [0.1 * MDEG, 0.2 * MDEG, 0.3 * MDEG, 0.4 * MDEG],
            "mu": [0.0012, 0.0015, 0.0018, 0.002], "a": [1.2, 1.23, 1.27, 1.3]}
    load = os.getloadavg()[0]
    figures = _dask_sweeps(gbt(), grid, _real_grid())
    figures["dask_load_average_1min_before"] = load
    f = figures
    print(f"dask: {f['dask_cases']} short undithered cases (40 s at 1 ms, about 10 ms "
          f"each, so that the overhead shows): pool 1 worker {f['dask_pool_1_worker_s']:.3f} "
          f"s, dask 1 worker {f['dask_1_worker_s']:.3f} s ({f['dask_overhead_per_case_ms']:.2f}"
          f" ms per case; without the malloc setting {f['dask_1_worker_no_trim_s']:.3f} s), "
          f"2 workers {f['dask_2_workers_s']:.3f} s (speed-up "
          f"{f['dask_short_speedup_2_vs_1']:.2f}: a 0.3 s sweep, where the fixed costs of a "
          f"sweep weigh); tables identical: {f['dask_tables_identical']}")
    for p, how in (("dask", "with toolkit.studies.sweeps.DASK_CONFIG"),
                   ("dask_default", "with dask's default settings")):
        print(f"dask speed-up on a sweep of realistic cases ({f['dask_real_cases']} "
              f"dithered and undithered 40 s cases at the default resolving step, as the "
              f"pool benchmark's), {how}: 1 worker {f[p + '_real_1_worker_s']:.2f} s, 2 "
              f"workers {f[p + '_real_2_workers_s']:.2f} s (best runs); speed-up "
              f"{f[p + '_speedup_2_vs_1']:.2f} (median over {f[p + '_pairs_used']} "
              f"{'quiet ' if f[p + '_quiet_runs_used'] else ''}pairs of "
              f"{f[p + '_pairs_run']}, range {f[p + '_speedup_pairs_min']:.2f}-"
              f"{f[p + '_speedup_pairs_max']:.2f}); tables identical: "
              f"{f[p + '_real_tables_identical']}")
    return figures


def _real_grid() -> dict:
    from toolkit.core.units import DEG, MDEG

    return {"amplitude": [0.0, 0.1 * DEG, 0.18 * DEG, 0.25 * DEG],
            "rate": [0.1 * MDEG, 0.2 * MDEG, 0.3 * MDEG, 0.4 * MDEG],
            "mu": [0.0012, 0.0015, 0.0018, 0.002], "a": [1.27]}


def _estimate_figures(model, grid, measured: float) -> tuple[float, float]:
    """What the sweep estimates for ``grid`` on 2 workers before running (the figure
    ``max_time`` is checked against), and its ratio to the measured wall time."""
    from toolkit.studies import cases as cs
    from toolkit.studies import executors as ex
    from toolkit.studies.sweeps import _case_steps, _dithered_steps

    settings = cs.run_settings(duration=40.0, dt=None, window=(35.0, 40.0), ramp=0.0)
    nominal = cs.nominal_friction(model)
    cases = [cs.complete_case(c, nominal=nominal, settings=settings)
             for c in cs.expand_grid(grid)]
    _case_steps(model, cases, None, _dithered_steps(model, cases))
    todo = list(range(len(cases)))
    chunks = ex.case_chunks(cases, todo=todo, n_workers=2, chunksize=None)
    estimate = ex.estimate_time(model, cases=cases, chunks=chunks, n_workers=2)
    return estimate, estimate / measured


def run() -> dict:
    from toolkit.core.units import DEG, MDEG
    from toolkit.models.telescope import gbt

    dask_figures = run_dask()
    model = gbt()
    grid = {"amplitude": [0.0, 0.1 * DEG, 0.18 * DEG, 0.25 * DEG],
            "rate": [0.1 * MDEG, 0.2 * MDEG, 0.3 * MDEG, 0.4 * MDEG],
            "mu": [0.0012, 0.0015, 0.0018, 0.002], "a": [1.2, 1.23, 1.27, 1.3]}
    load_before = os.getloadavg()[0]
    runs, tables, pids = _time_sweeps(model, grid)
    identical = tables[1].rows == tables[2].rows
    quiet = {w: [t for t, o in r if o < QUIET] for w, r in runs.items()}
    sp = _pair_speedup(runs[1], runs[2], WANT_QUIET)
    n_quiet_pairs, use_quiet, pairs, speedup = (sp["quiet_pairs"], sp["quiet_used"],
                                                sp["pairs"], sp["speedup"])
    pick = quiet if use_quiet else {w: [t for t, _ in r] for w, r in runs.items()}
    best1, best2 = min(pick[1]), min(pick[2])
    cases = len(tables[1])
    busy = [o for r in runs.values() for _, o in r]
    print(f"sweep of {cases} cases x 40 s: 1 worker {best1:.3f} s, 2 workers {best2:.3f} s "
          f"(best runs); speed-up {speedup:.2f} (median over {len(pairs)} "
          f"{'quiet ' if use_quiet else ''}pairs of {len(runs[1])}, range {min(pairs):.2f}-"
          f"{max(pairs):.2f}; other processes used {min(busy):.2f}-{max(busy):.2f} cores); "
          f"tables identical: {identical}")
    estimate, est_over_best = _estimate_figures(model, grid, best2)
    print(f"the sweep's own estimate before running, 2 workers: {estimate:.3f} s, "
          f"{est_over_best:.2f} x the best measured run")
    from toolkit.design.selection import select_dither

    select_dither(model, rate=0.3 * MDEG)  # warm
    t0 = time.perf_counter()
    select_dither(model, rate=0.3 * MDEG)
    select_warm = time.perf_counter() - t0
    print(f"select_dither warm: {select_warm:.3f} s")
    sel_runs = _cold(["select"])
    sel_quiet = [t for t, o in sel_runs if o < QUIET]
    sel_use_quiet = len(sel_quiet) >= 3
    sel = sel_quiet if sel_use_quiet else [t for t, _ in sel_runs]
    print(f"dither select cold: median {statistics.median(sel):.2f} s over {len(sel)} "
          f"{'quiet ' if sel_use_quiet else ''}runs of {len(sel_runs)} (first "
          f"{sel_runs[0][0]:.2f} s)")
    return {
        "cases": cases,
        "case_duration_s": 40.0,
        "sweep_1_worker_s": best1,
        "sweep_2_workers_s": best2,
        "per_case_1_worker_ms": 1e3 * best1 / cases,
        "speedup_2_vs_1": speedup,
        "speedup_pairs_min": min(pairs),
        "speedup_pairs_max": max(pairs),
        "speedup_best_times": best1 / best2,
        "quiet_runs_used": use_quiet,
        "quiet_pairs": n_quiet_pairs,
        "pairs_run": len(runs[1]),
        "other_processes_cores_min": min(busy),
        "other_processes_cores_median": statistics.median(busy),
        "worker_processes_used": pids[2],
        "tables_identical": identical,
        "estimate_2_workers_s": estimate,
        "estimate_over_measured_2_workers": est_over_best,
        "select_warm_s": select_warm,
        "import_control_cold_s": _import_time("control"),
        "select_cold_first_s": sel_runs[0][0],
        "select_cold_s": statistics.median(sel),
        "select_cold_max_s": max(sel),
        "select_quiet_runs_used": sel_use_quiet,
        "select_runs": len(sel_runs),
        "load_average_1min_before": load_before,
        "load_average_1min_after": os.getloadavg()[0],
        **dask_figures,
    }
