"""Scaling with the size of the structural model: time and peak memory against n.

The GBT-like model with extra lightly damped structural modes
(`toolkit.models.examples.gbt_with_modes`), n = 16 to 512 states, tracking at 0.3 mdeg/s. For
each n, one fresh process (so that its peak resident memory is the step's own) measures,
after one warm-up call:

- ``simulate``: a 40 s run at dt = 1 ms (`TelescopeModel.track`, no dither);
- ``exact``: `predict_limit_cycle(..., method="exact")`;
- ``df``: `predict_limit_cycle(..., method="df")`;
- ``select``: `select_dither` at that rate;
- ``scan_dense`` / ``scan_hessenberg``: the describing-function method's frequency scan
  (4000 frequencies, velocity per friction) by one dense LU per frequency and by the
  Hessenberg reduction of `toolkit.linear.freqresp`, on the same matrices; their ratio
  ``scan_speedup`` is measured in the same process (up to 256 states: the dense scan
  at 512 takes minutes).

Each step also records its processor time (``*_cpu_s``, all threads of the process):
on a shared machine the wall time of a step grows with the load, its processor time
far less.

Peak memory (``*_mb``) is the process's largest resident set during the step's calls
(its high-water mark ``VmHWM``, restarted from the resident set just before them with
Linux's ``/proc/self/clear_refs``) minus that resident set, i.e. what the calls added
(the warm-up's compilation included); ``*_rss_mb`` is the largest resident set itself.
Where the mark cannot be restarted, the process's ``ru_maxrss`` serves (then the imports'
own peak can hide a smaller one of the calls). Fitted exponents
are least-squares slopes of log(time) against log(n) over n >= 64, where the O(n^3) and
O(n^2) parts dominate fixed costs.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np

SIZES = (16, 32, 64, 128, 256, 512)
#: the largest size at which the dense scan (one complex LU per frequency) is timed
DENSE_SCAN_UP_TO = 256
STEPS = ("simulate", "exact", "df", "select")

# ratios of the same run, and the absolute bounds (figures of an idle machine): at 512
# states df under 2 s, exact and select_dither under 3 s, the largest resident set
# under 1 GB; at 256 states select_dither under 1 s; at 16 states no step slower than
# the dense implementation this replaced measured (simulate 0.012 s, exact 0.26 s, df
# 0.11 s, select_dither 0.49 s)
BEFORE_16 = {"simulate": 0.012, "exact": 0.26, "df": 0.11, "select": 0.49}
TARGETS = {
    "scan_speedup_256": (">=", 5.0),
    "df_over_dense_scan_256": ("<", 0.5),
    "df_512_s": ("<", 2.0),
    "exact_512_s": ("<", 3.0),
    "select_512_s": ("<", 3.0),
    "peak_mb_512": ("<", 1024.0),
    "select_256_s": ("<", 1.0),
    **{f"{s}_16_over_before": ("<=", 1.0) for s in BEFORE_16},
}

_CHILD = r"""
import json, resource, statistics, sys, time
import numpy as np
from toolkit.models.examples import gbt_with_modes
from toolkit.core.units import MDEG
from toolkit.analysis.limitcycle import predict_limit_cycle
from toolkit.design.selection import select_dither
from toolkit.linear.freqresp import HessenbergForm, dense_response
from toolkit.linear.averaged import as_loop

n = int(sys.argv[1]); step = sys.argv[2]
rate = 0.3 * MDEG
model = gbt_with_modes(n_states=n)

def call():
    if step == "simulate":
        return model.track(rate, duration=40.0, dt=1e-3)
    if step in ("exact", "df"):
        return predict_limit_cycle(model.plant, model.friction, inputs={"rate": rate},
                                   method=step)
    if step == "select":
        return select_dither(model, rate=rate)
    loop = as_loop(model.plant)
    b, c = loop.B[:, loop.i_f], loop.C[loop.o_v]
    w = np.geomspace(1e-3, 1e4, 4000)
    if step == "scan_dense":
        return dense_response(loop.A, b, c, w)
    return HessenbergForm(loop.A).response(w, b, c)

def status_kb(field):
    with open("/proc/self/status") as fh:
        for line in fh:
            if line.startswith(field + ":"):
                return int(line.split()[1])

# the high-water mark restarts from the resident set now (Linux: clear_refs 5), so that
# the peak is the calls' own and not that of the imports
try:
    with open("/proc/self/clear_refs", "w") as fh:
        fh.write("5")
    own_peak = True
except OSError:
    own_peak = False
rss0 = status_kb("VmRSS")
call()
ts, cs = [], []
for _ in range(int(sys.argv[3])):
    t0 = time.perf_counter(); c0 = time.process_time(); res = call()
    ts.append(time.perf_counter() - t0); cs.append(time.process_time() - c0)
peak = status_kb("VmHWM") if own_peak else resource.getrusage(resource.RUSAGE_SELF).ru_maxrss

def figures(r):
    # the result's numbers (for the comparison with another revision): its float fields,
    # the peak-to-peak outputs and the multipliers' moduli
    import dataclasses
    out = {}
    if not dataclasses.is_dataclass(r):
        return out
    for f in dataclasses.fields(r):
        v = getattr(r, f.name)
        if isinstance(v, float) and v == v:
            out[f.name] = v
        elif f.name == "peak_to_peak" and isinstance(v, dict):
            out.update({"ptp " + k: float(x) for k, x in v.items()})
        elif f.name == "multipliers" and v is not None and len(v):
            out.update({f"|multiplier {i}|": float(x)
                        for i, x in enumerate(sorted(np.abs(v), reverse=True)[:3])})
    return out

print(json.dumps({"time": statistics.median(ts), "cpu": statistics.median(cs),
                  "peak_mb": max(peak - rss0, 0) / 1024,
                  "rss_mb": peak / 1024, "own_peak": own_peak, "result": figures(res)}))
"""


def _measure(n: int, step: str, repeat: int) -> dict:
    out = subprocess.run([sys.executable, "-c", _CHILD, str(n), step, str(repeat)],
                         capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def _slope(ns, ts) -> float:
    x = np.log([n for n in ns if n >= 64])
    y = np.log([t for n, t in zip(ns, ts, strict=True) if n >= 64])
    return float(np.polyfit(x, y, 1)[0])


def run() -> dict:
    figures: dict = {}
    rows = []
    print(f"{'n':>5} " + " ".join(f"{s + ' s':>12} {s + ' MB':>11}" for s in STEPS)
          + f" {'scan dense s':>13} {'scan hess s':>12}")
    for n in SIZES:
        repeat = 3 if n <= 64 else 1
        row = {"n": n}
        scans = ("scan_dense", "scan_hessenberg") if n <= DENSE_SCAN_UP_TO else ("scan_hessenberg",)
        for step in STEPS + scans:
            r = _measure(n, step, repeat)
            row[f"{step}_s"] = r["time"]
            row[f"{step}_cpu_s"] = r["cpu"]
            row[f"{step}_mb"] = r["peak_mb"]
            row[f"{step}_rss_mb"] = r["rss_mb"]
        row.setdefault("scan_dense_s", math.nan)
        row["scan_speedup"] = row["scan_dense_s"] / row["scan_hessenberg_s"]
        rows.append(row)
        print(f"{n:>5} " + " ".join(f"{row[s + '_s']:>12.4g} {row[s + '_mb']:>11.1f}"
                                     for s in STEPS)
              + f" {row['scan_dense_s']:>13.4g} {row['scan_hessenberg_s']:>12.4g}",
              flush=True)
    figures["table"] = rows
    for step in STEPS + ("scan_hessenberg",):
        figures[f"{step}_exponent"] = _slope(SIZES, [r[f"{step}_s"] for r in rows])
    dense_rows = [r for r in rows if r["n"] <= DENSE_SCAN_UP_TO]
    figures["scan_dense_exponent"] = _slope([r["n"] for r in dense_rows],
                                            [r["scan_dense_s"] for r in dense_rows])
    by_n = {r["n"]: r for r in rows}
    mid, last = by_n[256], rows[-1]
    figures["scan_speedup_256"] = mid["scan_speedup"]
    figures["df_over_dense_scan_256"] = mid["df_s"] / mid["scan_dense_s"]
    for r in (mid, last):
        k = r["n"]
        figures[f"peak_mb_{k}"] = max(r[f"{s}_rss_mb"] for s in STEPS)
        for s_ in STEPS:
            figures[f"{s_}_{k}_s"] = r[f"{s_}_s"]
            figures[f"{s_}_{k}_cpu_s"] = r[f"{s_}_cpu_s"]
    for s_, before in BEFORE_16.items():
        figures[f"{s_}_16_over_before"] = rows[0][f"{s_}_s"] / before
    print("fitted exponents (n >= 64): " + ", ".join(
        f"{s} {figures[f'{s}_exponent']:.2f}" for s in STEPS + ("scan_dense", "scan_hessenberg")))
    print(f"n = 256: Hessenberg scan {mid['scan_speedup']:.1f} x faster than the dense one; "
          f"the whole df method takes {figures['df_over_dense_scan_256']:.2f} x the dense "
          f"scan alone; largest resident set {figures['peak_mb_256']:.0f} MB")
    n_last = last["n"]
    print(f"n = {n_last}: " + ", ".join(
        f"{s} {last[s + '_s']:.3g} s (processor {last[s + '_cpu_s']:.3g} s)" for s in STEPS)
        + f"; largest resident set {figures[f'peak_mb_{n_last}']:.0f} MB")
    assert all(math.isfinite(r["scan_speedup"]) for r in dense_rows)
    return figures
