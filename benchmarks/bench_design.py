"""select_dither against the simulation sweep it replaces, measured in the same run.

On the GBT model at 0.3 mdeg/s, ``select_dither`` searches 25 frequencies x 120
amplitudes (plus a 101-point refinement) from linear analysis. The sweep it replaces
runs the reference simulator (40 s from rest, window 35-40 s) over the same grid. This
benchmark times:

- ``select_ms``: ``select_dither`` warm, median of 7 calls;
- ``sweep_subgrid_s``: a real ``simulate_batch`` sweep of 8 x 8 points of that grid on
  2 worker threads at the paper's 1 ms step (the cheapest step; the validation uses a
  finer one), giving the cost per simulated case ``per_case_ms``;
- ``sweep_full_grid_s``: that cost times the 3000 cases of the full grid, an estimate
  (running all 3000 would occupy both cores for a while);
  ``speedup_full_grid_resolved`` the same at the resolved step below;
- ``fig8_sweep_s``: a real 17-amplitude sweep at the chosen frequency only, the paper's
  Fig. 8, at 1 ms; ``fig8_sweep_resolved_s`` the same at the step
  :func:`toolkit.validation.validate` uses to resolve the dither (320.618 steps per
  period).

Speed-ups are ratios of times measured in this run.
"""

from __future__ import annotations

import statistics
import time

import numpy as np

TARGETS = {"select_ms": ("<", 500.0), "speedup_full_grid": (">=", 50.0)}


def run() -> dict:
    from toolkit.design import select_dither
    from toolkit.dither import Dither
    from toolkit.simulate import simulate_batch
    from toolkit.telescope import gbt
    from toolkit.units import MDEG

    m = gbt()
    rate = 0.3 * MDEG
    d = select_dither(m, rate=rate)  # warm-up (imports, generated code)
    times = []
    for _ in range(7):
        t0 = time.perf_counter()
        d = select_dither(m, rate=rate)
        times.append(time.perf_counter() - t0)
    select_s = statistics.median(times)

    f_grid = np.geomspace(3 * max(m.params["mode_frequency"].value), m.sample_rate / 10, 8)
    a_grid = d.amplitude * np.geomspace(0.25, 4.0, 8)

    def cases(freqs, amps):
        return [{"inputs": {"rate": rate, "dither": Dither(float(a), float(f), ramp=5.0)}}
                for f in freqs for a in amps]

    simulate_batch(m.plant, cases(f_grid[:1], a_grid[:2]), 40.0, 1e-3, friction=m.friction,
                   summary=(35.0, 40.0))  # compile
    sub = cases(f_grid, a_grid)
    t0 = time.perf_counter()
    simulate_batch(m.plant, sub, 40.0, 1e-3, friction=m.friction, summary=(35.0, 40.0))
    sub_s = time.perf_counter() - t0
    per_case = sub_s / len(sub)
    full_cases = 25 * 120
    t0 = time.perf_counter()
    simulate_batch(m.plant, cases([d.frequency], d.amplitude * np.geomspace(0.25, 4.0, 17)),
                   40.0, 1e-3, friction=m.friction, summary=(35.0, 40.0))
    fig8_s = time.perf_counter() - t0
    from toolkit.validation import STEPS_PER_PERIOD
    dt_fine = 1.0 / (STEPS_PER_PERIOD * d.frequency)
    t0 = time.perf_counter()
    simulate_batch(m.plant, cases([d.frequency], d.amplitude * np.geomspace(0.25, 4.0, 17)),
                   40.0, dt_fine, friction=m.friction, summary=(35.0, 40.0))
    fig8_fine_s = time.perf_counter() - t0
    figures = {
        "select_ms": 1e3 * select_s,
        "select_min_ms": 1e3 * min(times),
        "grid_searched": "25 frequencies x 120 amplitudes + 101 refined",
        "chosen_amplitude_deg_s": d.amplitude / (np.pi / 180),
        "chosen_frequency_hz": d.frequency,
        "sweep_subgrid_cases": len(sub),
        "sweep_subgrid_s": sub_s,
        "per_case_ms": 1e3 * per_case,
        "sweep_full_grid_s": per_case * full_cases,
        "fig8_sweep_cases": 17,
        "fig8_sweep_s": fig8_s,
        "fig8_sweep_resolved_dt_ms": 1e3 * dt_fine,
        "fig8_sweep_resolved_s": fig8_fine_s,
        "speedup_full_grid": per_case * full_cases / select_s,
        "speedup_subgrid": sub_s / select_s,
        "speedup_fig8_sweep": fig8_s / select_s,
        "speedup_fig8_sweep_resolved": fig8_fine_s / select_s,
        "speedup_full_grid_resolved": fig8_fine_s / 17 * full_cases / select_s,
    }
    for k, v in figures.items():
        print(f"  {k:24s} {v:.4g}" if isinstance(v, float) else f"  {k:24s} {v}")
    return figures


if __name__ == "__main__":
    run()
