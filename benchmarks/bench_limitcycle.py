"""Speed of limit-cycle prediction on the GBT-like model, against a 40 s simulation.

The question a servo engineer asks ("will the axis limit-cycle at 0.3 mdeg/s, and how
large?") is answered by `predict_limit_cycle` without a long run. Figures, all measured
in the same run on `toolkit.telescope.gbt()` at 0.3 mdeg/s, no dither:

- ``exact_s``: median wall time of `predict_limit_cycle(..., method="exact")` (iteration
  from rest, Newton shooting, central-difference Jacobian, one period sampled);
- ``df_s``: the same for ``method="df"``;
- ``critical_rate_s``: `critical_rate` over (0.25, 0.5) mdeg/s to 1 %;
- ``sim40_s``: a warm 40 s `simulate()` at dt = 1 ms (which shows the cycle's first
  period only: the exact cycle's period is about 52 s, six stick-slip events), and
  ``sim_settled_s``: the simulation needed to measure the settled cycle the exact method
  returns (8 periods + 40 s, as in the validation test);
- ``exact_vs_sim40`` and ``exact_vs_settled``: exact_s divided by those (ratios of the
  same run);
- accuracy: ``period_err`` and ``ptp_cross_el_err``, relative differences of the exact
  cycle and the settled simulation (last whole period).
"""

from __future__ import annotations

import statistics
import time

import numpy as np

TARGETS = {
    "exact_s": ("<", 1.0),
    "df_s": ("<", 0.5),
    "period_err": ("<", 0.02),
    "ptp_cross_el_err": ("<", 0.02),
}


def _median_time(fn, repeat):
    ts = []
    out = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts), out


def run() -> dict:
    from toolkit.limitcycle import critical_rate, predict_limit_cycle
    from toolkit.simulate import simulate
    from toolkit.telescope import gbt
    from toolkit.units import MDEG

    m = gbt()
    P, law, rate = m.plant, m.friction, 0.3 * MDEG
    inputs = {"rate": rate}
    predict_limit_cycle(P, law, inputs)  # warm caches
    simulate(P, law, 1.0, 1e-3, inputs=inputs)  # compile
    exact_s, lc = _median_time(lambda: predict_limit_cycle(P, law, inputs), 5)
    df_s, df = _median_time(lambda: predict_limit_cycle(P, law, inputs, method="df"), 5)
    crit_s, cr = _median_time(
        lambda: critical_rate(P, law, bracket=(0.25 * MDEG, 0.5 * MDEG), rtol=0.01), 1)
    sim40_s, _ = _median_time(lambda: simulate(P, law, 40.0, 1e-3, inputs=inputs), 5)
    dur = 8 * lc.period + 40.0
    settled_s, res = _median_time(lambda: simulate(P, law, dur, 1e-3, inputs=inputs), 3)
    on = np.flatnonzero(np.diff(res.stuck.astype(int)) == 1) + 1
    i0, i1 = on[-1 - lc.events_per_period], on[-1]
    T_sim = res.t[i1] - res.t[i0]
    ptp_sim = float(np.ptp(res["cross_elevation_error"][i0:i1]))
    figures = {
        "exact_s": exact_s,
        "df_s": df_s,
        "critical_rate_s": crit_s,
        "sim40_s": sim40_s,
        "sim_settled_s": settled_s,
        "exact_vs_sim40": exact_s / sim40_s,
        "exact_vs_settled": exact_s / settled_s,
        "period_s": lc.period,
        "events_per_period": lc.events_per_period,
        "period_sim_s": float(T_sim),
        "period_err": abs(lc.period / T_sim - 1),
        "ptp_cross_el_mdeg": lc.peak_to_peak["cross_elevation_error"] / MDEG,
        "ptp_cross_el_sim_mdeg": ptp_sim / MDEG,
        "ptp_cross_el_err": abs(lc.peak_to_peak["cross_elevation_error"] / ptp_sim - 1),
        "df_ptp_cross_el_mdeg": df.peak_to_peak.get("cross_elevation_error", float("nan"))
        / MDEG,
        "df_period_s": df.period,
        "critical_rate_mdeg_s": cr.rate / MDEG,
    }
    for k, v in figures.items():
        print(f"  {k:24s} {v:.6g}" if isinstance(v, float) else f"  {k:24s} {v}")
    return figures
