"""Run every benchmark module ``benchmarks/bench_*.py`` and record its figures.

Each module defines ``run() -> dict``: it prints what it measures and returns the
figures (plain numbers, strings, booleans), which are written to
``benchmarks/results/<name>.json`` together with the machine, the date and the
machine's load (``os.getloadavg()`` before and after the module ran: these machines are
shared, and a timing means little without it). A module may define ``TARGETS``, a dict
of figure name -> (comparison, bound) such as ``{"sweep_over_select": (">=", 10.0)}``.
Targets are ratios of times measured in the same run (against the floor, against
python-control, against the sweep a design replaces, against ``import control``), so
that they hold on a loaded machine as on an idle one; the few absolute bounds that
remain are marked in the module. Every missed target is listed at the end, with its
value, bound and the load, and the run exits non-zero.

Usage: ``python -m benchmarks.run [name ...]`` (``make bench``).
"""

from __future__ import annotations

import datetime as _dt
import importlib
import json
import os
import platform
import sys
from pathlib import Path

# One BLAS thread per process, as `make test` and `make bench` run (the Makefile), set
# before numpy loads and inherited by the benchmarks' child processes: the toolkit's
# matrices are small, and a threaded BLAS on these loaded 2-core machines made
# select_dither several times slower (measured 3 x at 16 states, 14 x at 256)
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from toolkit.core.files import atomic_write  # noqa: E402

HERE = Path(__file__).resolve().parent
RESULTS = HERE / "results"

_OPS = {"<": lambda a, b: a < b, "<=": lambda a, b: a <= b,
        ">": lambda a, b: a > b, ">=": lambda a, b: a >= b}


def _check(figures: dict, targets: dict) -> list[str]:
    missed = []
    for key, (op, bound) in targets.items():
        if key not in figures:
            missed.append(f"{key}: not measured")
        elif not _OPS[op](figures[key], bound):
            missed.append(f"{key} = {figures[key]:.4g}, target {op} {bound}")
    return missed


def _load() -> list[float]:
    """The 1, 5 and 15 minute load averages (runnable processes; the machine's cores
    are ``os.cpu_count()``)."""
    return [round(x, 2) for x in os.getloadavg()]


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    names = argv or sorted(p.stem[len("bench_"):] for p in HERE.glob("bench_*.py"))
    RESULTS.mkdir(exist_ok=True)
    missed_all = []
    for name in names:
        mod = importlib.import_module(f"benchmarks.bench_{name}")
        print(f"== {name} ==", flush=True)
        load_start = _load()
        figures = mod.run()
        load_end = _load()
        targets = getattr(mod, "TARGETS", {})
        missed = _check(figures, targets)
        record = {
            "benchmark": name,
            "date": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
            "machine": {"python": platform.python_version(), "cpus": os.cpu_count(),
                        "processor": platform.machine(),
                        "blas_threads": os.environ.get("OPENBLAS_NUM_THREADS")},
            "load": {"start": load_start, "end": load_end,
                     "meaning": "os.getloadavg(): 1, 5, 15 minute averages"},
            "figures": figures,
            "targets": {k: f"{op} {b}" for k, (op, b) in targets.items()},
            "met": not missed,
            "missed": missed,
        }
        atomic_write(RESULTS / f"{name}.json", json.dumps(record, indent=2, default=float) + "\n")
        print(f"  load {load_start[0]:g} -> {load_end[0]:g} (1 min, {os.cpu_count()} cpus)")
        for line in missed:
            print(f"  TARGET MISSED: {line}")
        missed_all += [f"{name}: {line} (load {load_start[0]:g} -> {load_end[0]:g})"
                       for line in missed]
    if missed_all:
        print(f"{len(missed_all)} target(s) missed:", file=sys.stderr)
        for line in missed_all:
            print(f"  {line}", file=sys.stderr)
        return 1
    print("all targets met")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
