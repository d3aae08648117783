"""Speed of the friction numerics and the cost of importing them.

Figures:

- ``df_10k_median_ms``: ``DitheredFriction(Tc, d0).describing_function`` on 10,000
  amplitudes spanning both elliptic branches (sine dither), median of repeats, ms;
  also the other waveforms and the relay for comparison.
- ``import_friction_s`` / ``import_control_s``: medians of cold interpreter runs of
  ``python -c "import toolkit.friction"`` and ``python -c "import control"``, wall
  time, s, measured alternately in the same run; ``import_friction_minus_control_s``
  is their difference (negative: the friction module loads faster than python-control
  alone, which it does not import). The ``*_cpu_s`` figures are the same for the
  child's CPU time (user + system), which a loaded machine disturbs less than the wall
  clock.
- ``import_after_control_s``: what ``import toolkit.friction`` adds once control is
  loaded, from ``python -X importtime`` (cumulative time of that module), median, s.
- ``sympy_loaded``: 1 if importing toolkit.friction loaded sympy (it must not).
- ``df_python_control_per_amplitude_ms``: python-control's numeric
  ``control.describing_function`` of the same element, per amplitude (one call on 100 of
  the amplitudes), and ``df_10k_speedup_vs_python_control`` the ratio of the costs per
  amplitude (target);
  ``import_friction_over_control_cpu`` the import's CPU time over ``import control``'s
  (target).
"""

from __future__ import annotations

import os
import resource
import statistics
import subprocess
import sys
import time

import numpy as np

# Targets are ratios of the same run: the analytic describing function against
# python-control's numeric one on the same amplitudes, and the import of toolkit.friction
# (which no longer imports python-control: its describing-function classes are loaded on
# first use) against ``import control``, on CPU time, which a loaded machine disturbs
# less than the wall clock.
TARGETS = {"df_10k_speedup_vs_python_control": (">=", 50.0),
           "import_friction_over_control_cpu": ("<", 0.5), "sympy_loaded": ("<=", 0)}

REPEATS = 50
IMPORT_REPEATS = 7


def _median_ms(fn, arg, repeats=REPEATS):
    fn(arg)  # warm
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn(arg)
        times.append(time.perf_counter() - t0)
    return 1e3 * statistics.median(times)


def _cold(code: str) -> tuple[float, float]:
    """Wall and CPU time of a fresh interpreter running ``code``, s."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-c", code], check=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def run() -> dict:
    from toolkit.friction import CoulombFriction, DitheredFriction

    Tc, d0 = 5642.0, 0.18 * np.pi / 180.0
    amps = np.linspace(0.0, 10.0 * d0, 10_000)
    fig = {}
    fig["df_10k_median_ms"] = _median_ms(DitheredFriction(Tc, d0).describing_function, amps)
    for wf in ("triangle", "square", "gaussian"):
        fig[f"df_10k_{wf}_median_ms"] = _median_ms(
            DitheredFriction(Tc, d0, waveform=wf).describing_function, amps)
    fig["df_10k_coulomb_median_ms"] = _median_ms(CoulombFriction(Tc).describing_function,
                                                 amps)
    import control as ct

    few = amps[1::100]  # python-control's loop takes about 10 ms per amplitude
    t0 = time.perf_counter()
    ct.describing_function(DitheredFriction(Tc, d0), few, try_method=False)
    fig["df_python_control_per_amplitude_ms"] = 1e3 * (time.perf_counter() - t0) / few.size
    fig["df_10k_speedup_vs_python_control"] = (
        fig["df_python_control_per_amplitude_ms"] / (fig["df_10k_median_ms"] / amps.size))
    t_fr, t_ct = [], []
    for _ in range(IMPORT_REPEATS):  # alternate, so that load drifts hit both alike
        t_ct.append(_cold("import control"))
        t_fr.append(_cold("import toolkit.friction"))
    for i, kind in enumerate(("s", "cpu_s")):
        fig[f"import_control_{kind}"] = statistics.median(t[i] for t in t_ct)
        fig[f"import_friction_{kind}"] = statistics.median(t[i] for t in t_fr)
        fig[f"import_friction_minus_control_{kind}"] = (fig[f"import_friction_{kind}"]
                                                        - fig[f"import_control_{kind}"])
    inc = []
    for _ in range(IMPORT_REPEATS):
        err = subprocess.run([sys.executable, "-X", "importtime", "-c",
                              "import control, toolkit.friction"], check=True,
                             capture_output=True, text=True).stderr
        line = [ln for ln in err.splitlines() if ln.endswith("| toolkit.friction")][-1]
        inc.append(int(line.split("|")[1]) * 1e-6)
    fig["import_after_control_s"] = statistics.median(inc)
    fig["import_friction_over_control_cpu"] = (fig["import_friction_cpu_s"]
                                               / fig["import_control_cpu_s"])
    out = subprocess.run([sys.executable, "-c",
                          "import sys, toolkit.friction; print(int('sympy' in sys.modules))"],
                         check=True, capture_output=True, text=True)
    fig["sympy_loaded"] = int(out.stdout.strip())
    fig["load_average_1min"] = os.getloadavg()[0]
    for k, v in fig.items():
        print(f"  {k:28s} {v:.4g}")
    return fig
