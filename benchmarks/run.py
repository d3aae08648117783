"""Run every benchmark module ``benchmarks/bench_*.py`` and record its figures.

Each module defines ``run() -> dict``: it prints what it measures and returns the
figures (plain numbers, strings, booleans), which are written to
``benchmarks/results/<name>.json`` together with the machine and the date. A module may
define ``TARGETS``, a dict of figure name -> (comparison, bound) such as
``{"median_ms": ("<", 10.0)}``; a missed target makes the run exit non-zero.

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


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    names = argv or sorted(p.stem[len("bench_"):] for p in HERE.glob("bench_*.py"))
    RESULTS.mkdir(exist_ok=True)
    failed = []
    for name in names:
        mod = importlib.import_module(f"benchmarks.bench_{name}")
        print(f"== {name} ==", flush=True)
        figures = mod.run()
        targets = getattr(mod, "TARGETS", {})
        missed = _check(figures, targets)
        record = {
            "benchmark": name,
            "date": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
            "machine": {"python": platform.python_version(), "cpus": os.cpu_count(),
                        "processor": platform.machine()},
            "figures": figures,
            "targets": {k: f"{op} {b}" for k, (op, b) in targets.items()},
            "met": not missed,
        }
        tmp = RESULTS / f"{name}.json.tmp"
        tmp.write_text(json.dumps(record, indent=2, default=float) + "\n")
        tmp.replace(RESULTS / f"{name}.json")
        for line in missed:
            print(f"  TARGET MISSED: {line}")
        if missed:
            failed.append(name)
    if failed:
        print(f"targets missed in: {', '.join(failed)}")
        return 1
    print("all targets met")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
