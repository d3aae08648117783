"""The large-model steps against the code of another revision, in one run: ratios.

The *scaling* benchmark gives absolute times, which on these shared machines move with
the load by a factor of several. Here the steps that dominate at 256 and 512 states
(``exact``, ``select``, ``df``: `predict_limit_cycle` and `select_dither` on
`toolkit.models.examples.gbt_with_modes`, the *scaling* benchmark's own child process
and measurement) are timed alternately on this tree and on a base revision of the same
repository (``git archive`` of ``DITHER_BENCH_BASE`` into a temporary folder), for
``DITHER_BENCH_ROUNDS`` rounds (default 2), so that both see the same load; the figures
are the medians of each side and their ratio ``*_over_base`` (wall time and processor
time), with the largest resident set of each side. Without ``DITHER_BENCH_BASE`` (a
commit, branch or tag) nothing is measured and the record says so.

The results are compared too: ``*_result_rel`` is the largest relative difference
between the two sides' figures of the result (its float fields: period, amplitude,
frequency, the design's amplitude, frequency and predicted errors; the peak-to-peak
outputs), ``*_multiplier_rel`` that of the three largest multipliers' moduli relative
to the largest (the exact method's), each over the last round.
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

from benchmarks.bench_scaling import _CHILD

ROOT = Path(__file__).resolve().parent.parent
CASES = ((512, "exact"), (512, "select"), (256, "select"), (256, "exact"), (512, "df"))


def _export(rev: str, into: Path) -> str:
    """The tree of ``rev`` written to ``into``; returns the full commit name."""
    commit = subprocess.run(["git", "rev-parse", "--verify", f"{rev}^{{commit}}"], cwd=ROOT,
                            capture_output=True, text=True, check=True).stdout.strip()
    archive = subprocess.run(["git", "archive", commit], cwd=ROOT, capture_output=True,
                             check=True).stdout
    subprocess.run(["tar", "-x", "-C", str(into)], input=archive, check=True)
    return commit


def _measure(tree: Path, n: int, step: str) -> dict:
    env = dict(os.environ, PYTHONPATH=str(tree))
    out = subprocess.run([sys.executable, "-c", _CHILD, str(n), step, "1"], cwd=tree, env=env,
                         capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def run() -> dict:
    base = os.environ.get("DITHER_BENCH_BASE")
    if not base:
        print("DITHER_BENCH_BASE not set (a revision to compare with): nothing measured")
        return {"measured": False}
    rounds = int(os.environ.get("DITHER_BENCH_ROUNDS", "2"))
    figures: dict = {"measured": True, "rounds": rounds}
    with tempfile.TemporaryDirectory(prefix="bench-base-") as tmp:
        figures["base"] = _export(base, Path(tmp))
        trees = {"this": ROOT, "base": Path(tmp)}
        got: dict = {}
        for r in range(rounds):
            for n, step in CASES:
                for side, tree in trees.items():
                    m = _measure(tree, n, step)
                    got.setdefault((n, step, side), []).append(m)
                    print(f"round {r}: n = {n} {step} {side}: {m['time']:.3g} s (processor "
                          f"{m['cpu']:.3g} s), resident {m['rss_mb']:.0f} MB, load "
                          f"{os.getloadavg()[0]:.3g}", flush=True)
    for n, step in CASES:
        key = f"{step}_{n}"
        for side in trees:
            runs = got[(n, step, side)]
            figures[f"{key}_{side}_s"] = statistics.median(m["time"] for m in runs)
            figures[f"{key}_{side}_cpu_s"] = statistics.median(m["cpu"] for m in runs)
            figures[f"{key}_{side}_rss_mb"] = max(m["rss_mb"] for m in runs)
        figures[f"{key}_over_base"] = figures[f"{key}_this_s"] / figures[f"{key}_base_s"]
        figures[f"{key}_cpu_over_base"] = (figures[f"{key}_this_cpu_s"]
                                           / figures[f"{key}_base_cpu_s"])
        this_r, base_r = (got[(n, step, side)][-1].get("result", {}) for side in trees)
        common = [k for k in this_r if k in base_r]
        mult = [k for k in common if k.startswith("|multiplier")]
        rel = [abs(this_r[k] - base_r[k]) / abs(base_r[k]) for k in common
               if k not in mult and base_r[k] != 0.0]
        figures[f"{key}_result_rel"] = max(rel, default=0.0)
        figures[f"{key}_result_figures"] = len(rel)
        if mult:
            top = max(abs(base_r[k]) for k in mult) or 1.0
            figures[f"{key}_multiplier_rel"] = max(abs(this_r[k] - base_r[k]) / top
                                                   for k in mult)
        print(f"n = {n} {step}: {figures[f'{key}_this_s']:.3g} s against "
              f"{figures[f'{key}_base_s']:.3g} s ({figures[f'{key}_over_base']:.2f} x; "
              f"processor {figures[f'{key}_cpu_over_base']:.2f} x); results "
              f"{figures[f'{key}_result_rel']:.2g} relative over {len(rel)} figures"
              + (f", multipliers {figures[f'{key}_multiplier_rel']:.2g}" if mult else ""))
    return figures
