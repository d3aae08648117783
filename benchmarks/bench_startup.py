"""Start-up: numba compilation on first use, and the cold command line against
``import control``, all measured in the same run.

- ``compile_s``: a fresh process with an empty numba cache (a temporary
  ``NUMBA_CACHE_DIR``) runs its first `simulate` of the GBT-like model (40 s at 1 ms):
  compilation of the kernel included, i.e. the first-use cost of an installation;
- ``cached_s``: the same in a second fresh process with that cache now filled, and
  ``compile_cost_s`` the difference: what the first use of an installation costs once;
- ``import_control_s``: a fresh process that only runs ``import control``;
- ``select_cold_s`` and ``limit_cycle_cold_s``: whole ``dither select`` and ``dither
  limit-cycle`` processes (interpreter start included) with a filled cache;
- ``*_over_import_control``: the cold commands as multiples of ``import control``.

Each process figure is the median of five runs, interleaved, so that a drift of the
machine's speed affects all alike. Targets: both commands in under half the time of
``import control`` (they need no python-control object: the model keeps its plant as
matrices, and python-control, scipy.signal, scipy.optimize, matplotlib and numba are
imported only by the paths that use them). The compilation cost is a figure to state,
not to bound.
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

TARGETS = {"select_over_import_control": ("<", 0.5),
           "limit_cycle_over_import_control": ("<", 0.5)}

_SIM = ("from toolkit.models.telescope import gbt; from toolkit.core.units import MDEG; "
        "gbt().track(0.3 * MDEG, duration=40.0, dt=1e-3)")


def _wall(cmd, env=None) -> float:
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, capture_output=True, env=env)
    return time.perf_counter() - t0


def run() -> dict:
    exe = Path(sys.executable)
    dither = str(exe.with_name("dither"))
    figures: dict = {"load_average_1min_at_start": round(os.getloadavg()[0], 2)}
    comp, cached, imp, sel, lc = [], [], [], [], []
    for i in range(5):
        if i < 3:  # the compilation: three runs (each takes seconds)
            with tempfile.TemporaryDirectory() as cache:
                env = dict(os.environ, NUMBA_CACHE_DIR=cache)
                comp.append(_wall([sys.executable, "-c", _SIM], env))
                cached.append(_wall([sys.executable, "-c", _SIM], env))
        imp.append(_wall([sys.executable, "-c", "import control"]))
        sel.append(_wall([dither, "select", "--rate", "0.3mdeg/s"]))
        lc.append(_wall([dither, "limit-cycle", "--rate", "0.3mdeg/s"]))
    med = statistics.median
    figures.update(compile_s=med(comp), cached_s=med(cached), import_control_s=med(imp),
                   select_cold_s=med(sel), limit_cycle_cold_s=med(lc))
    figures["compile_cost_s"] = figures["compile_s"] - figures["cached_s"]
    figures["select_over_import_control"] = figures["select_cold_s"] / figures["import_control_s"]
    figures["limit_cycle_over_import_control"] = (figures["limit_cycle_cold_s"]
                                                  / figures["import_control_s"])
    figures["load_average_1min_at_end"] = round(os.getloadavg()[0], 2)
    print(f"first simulate in a fresh process: {figures['compile_s']:.2f} s with an empty "
          f"numba cache, {figures['cached_s']:.2f} s with it filled")
    print(f"import control {figures['import_control_s']:.2f} s; dither select "
          f"{figures['select_cold_s']:.2f} s ({figures['select_over_import_control']:.2f} x); "
          f"dither limit-cycle {figures['limit_cycle_cold_s']:.2f} s "
          f"({figures['limit_cycle_over_import_control']:.2f} x)")
    return figures
