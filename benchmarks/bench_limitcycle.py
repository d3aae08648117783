"""Speed of limit-cycle prediction on the GBT-like model, against a 40 s simulation.

The question a servo engineer asks ("will the axis limit-cycle at 0.3 mdeg/s, and how
large?") is answered by `predict_limit_cycle` without a long run. Figures, all measured
in the same run on `toolkit.models.telescope.gbt()` at 0.3 mdeg/s, no dither:

- ``exact_s``: median wall time of `predict_limit_cycle(..., method="exact")` (iteration
  from rest, Newton shooting with the exact Jacobian of the return map, one period
  sampled);
- ``df_s``: the same for ``method="df"``;
- ``critical_rate_s``: `critical_rate` over (0.25, 0.5) mdeg/s to 1 %;
- ``sim40_s``: a warm 40 s `simulate()` at dt = 1 ms (which shows the cycle's first
  period only: the exact cycle's period is about 26 s, three stick-slip events), and
  ``sim_settled_s``: the simulation needed to measure the settled cycle the exact method
  returns (8 periods + 40 s, run and measured by `compare_with_simulation`);
- ``exact_vs_sim40`` and ``exact_vs_settled``: exact_s divided by those, and
  ``df_vs_settled`` df_s divided by the settled simulation (ratios of the same run: the
  targets);
- accuracy: ``period_err`` and ``ptp_cross_el_err``, relative differences of the exact
  cycle and the settled simulation (last whole period).

Describing functions of the friction classes, numeric (one amplitude, 10^4 phases, the
projection `control.describing_function(F, A, 10_000, try_method=False)` computes):

- ``numeric_df_10k_s``: `DitheredFriction.numeric_describing_function` (the vectorised
  `__call__`, once per amplitude), median; ``numeric_df_10k_100amps_s`` the same for 100
  amplitudes;
- ``numeric_df_10k_pc_loop_s``: python-control's own loop over the phases (one scalar
  `__call__` each), and ``numeric_df_speedup`` the ratio of the two (same run);
- ``call_scalar_us``: one scalar `__call__` of `DitheredFriction` (sine), microseconds.

The accuracy table (``table``, printed and recorded) compares, on five cases, the exact
and describing-function predictions with the simulator at dt = 1 ms (settled, last whole
period): relay feedback of a third-order plant (Ts = Tc), a PID-positioned mass with
stiction, a telescope-like two-mass axis tracking at 1e-4 rad/s (the plants of
`toolkit.models.examples`, as in tests/analysis/test_limitcycle.py), and the GBT-like
model at 0.1 and 0.3 mdeg/s.
"""

from __future__ import annotations

import statistics
import time

from toolkit.models.examples import pid_mass, relay_plant, two_mass

TARGETS = {
    "exact_vs_settled": ("<", 1.5),
    "df_vs_settled": ("<", 1.0),
    "period_err": ("<", 0.02),
    "ptp_cross_el_err": ("<", 0.02),
    "numeric_df_speedup": (">=", 100.0),
}


def describing_function_speed() -> dict:
    import control as ct
    import numpy as np

    from toolkit.friction import DitheredFriction

    F = DitheredFriction(1.0, 0.5, waveform="sine")
    F.numeric_describing_function(0.7, 10_000)  # warm
    vec_s, n_vec = _median_time(lambda: F.numeric_describing_function(0.7, 10_000), 7)
    amps = np.linspace(0.1, 5.0, 100)
    vec100_s, _ = _median_time(lambda: F.numeric_describing_function(amps, 10_000), 3)
    loop_s, n_loop = _median_time(
        lambda: ct.describing_function(F, [0.7], 10_000, try_method=False), 1)
    xs = np.linspace(-1.0, 1.0, 2000)
    call_s, _ = _median_time(lambda: [F(float(x)) for x in xs], 3)
    figures = {
        "numeric_df_10k_s": vec_s,
        "numeric_df_10k_100amps_s": vec100_s,
        "numeric_df_10k_pc_loop_s": loop_s,
        "numeric_df_speedup": loop_s / vec_s,
        "numeric_df_same_value": bool(abs(complex(n_vec) - complex(n_loop[0])) < 1e-12),
        "call_scalar_us": call_s / xs.size * 1e6,
    }
    for k, v in figures.items():
        print(f"  {k:24s} {v:.6g}" if isinstance(v, float) else f"  {k:24s} {v}")
    return figures


def _median_time(fn, repeat):
    ts = []
    out = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts), out


def _simulated(plant, law, inputs, lc, output, x0=None):
    """Period and peak-to-peak of `output` over the last whole period of a settled run
    (10 periods + 40 s at 1 ms), measured by
    `toolkit.analysis.limitcycle.compare_with_simulation`."""
    from toolkit.analysis.limitcycle import compare_with_simulation

    sim = compare_with_simulation(plant, law, prediction=lc, inputs=inputs, x0=x0,
                                  duration=10 * lc.period + 40.0, dt=1e-3, outputs=[output])
    return sim.period, sim.peak_to_peak[output]


def accuracy_table():
    from toolkit.analysis.limitcycle import predict_limit_cycle
    from toolkit.core.units import MDEG
    from toolkit.friction.karnopp import Karnopp
    from toolkit.models.telescope import gbt

    m = gbt()
    cases = [
        ("relay, 3rd order, Ts = Tc", relay_plant(), Karnopp(0.7, 0.7, 1e-7), {},
         [0.0, 0.0, 1.0], "velocity", 1.0, "rad/s"),
        ("PID mass, Ts/Tc = 1.6", pid_mass(), Karnopp(0.5, 0.8, 1e-7), {"setpoint": 1.0},
         None, "position", 1.0, "m"),
        ("two-mass axis, 1e-4 rad/s", two_mass(), Karnopp(1.0, 1.3, 1e-7), {"rate": 1e-4},
         None, "error", 1.0, "rad"),
        ("GBT-like, 0.1 mdeg/s", m.plant, m.friction, {"rate": 0.1 * MDEG}, None,
         "cross_elevation_error", MDEG, "mdeg"),
        ("GBT-like, 0.3 mdeg/s", m.plant, m.friction, {"rate": 0.3 * MDEG}, None,
         "cross_elevation_error", MDEG, "mdeg"),
    ]
    rows = []
    for name, plant, law, inputs, x0, out, unit, uname in cases:
        ex = predict_limit_cycle(plant, law, inputs=inputs, x0=x0)
        df = predict_limit_cycle(plant, law, inputs=inputs, method="df")
        T_sim, p_sim = _simulated(plant, law, inputs, ex, out, x0)
        row = {
            "case": name, "output": out, "unit": uname,
            "events_per_period": ex.events_per_period,
            "period_sim": T_sim, "period_exact": ex.period,
            "period_exact_err": ex.period / T_sim - 1,
            "ptp_sim": p_sim / unit, "ptp_exact": ex.peak_to_peak[out] / unit,
            "ptp_exact_err": ex.peak_to_peak[out] / p_sim - 1,
            "stuck_sim_exact": ex.stuck_fraction,
            "df_exists": df.exists,
            "period_df": df.period if df.exists else float("nan"),
            "ptp_df": df.peak_to_peak[out] / unit if df.exists else float("nan"),
            "ptp_df_err": df.peak_to_peak[out] / p_sim - 1 if df.exists else float("nan"),
        }
        rows.append(row)
        print(f"  {name:28s} T sim {T_sim:9.5g} exact {ex.period:9.5g} "
              f"({row['period_exact_err']:+.1e}) df {row['period_df']:8.4g} | p-p {out} "
              f"sim {row['ptp_sim']:.5g} exact {row['ptp_exact']:.5g} "
              f"({row['ptp_exact_err']:+.1e}) df {row['ptp_df']:.4g} {uname}")
    return rows


def run() -> dict:
    from toolkit.analysis.limitcycle import (
        compare_with_simulation,
        critical_rate,
        predict_limit_cycle,
    )
    from toolkit.core.units import MDEG
    from toolkit.models.telescope import gbt
    from toolkit.simulation.simulator import simulate

    m = gbt()
    P, law, rate = m.plant, m.friction, 0.3 * MDEG
    inputs = {"rate": rate}
    predict_limit_cycle(P, law, inputs=inputs)  # warm caches
    simulate(P, law, 1.0, dt=1e-3, inputs=inputs)  # compile
    exact_s, lc = _median_time(lambda: predict_limit_cycle(P, law, inputs=inputs), 5)
    df_s, df = _median_time(lambda: predict_limit_cycle(P, law, inputs=inputs, method="df"), 5)
    crit_s, cr = _median_time(
        lambda: critical_rate(P, law, bracket=(0.25 * MDEG, 0.5 * MDEG), rtol=0.01), 1)
    sim40_s, _ = _median_time(lambda: simulate(P, law, 40.0, dt=1e-3, inputs=inputs), 5)
    dur = 8 * lc.period + 40.0
    settled_s, sim = _median_time(lambda: compare_with_simulation(
        P, law, prediction=lc, inputs=inputs, duration=dur, dt=1e-3,
        outputs=["cross_elevation_error"]), 3)
    T_sim = sim.period
    ptp_sim = sim.peak_to_peak["cross_elevation_error"]
    figures = {
        "exact_s": exact_s,
        "df_s": df_s,
        "critical_rate_s": crit_s,
        "sim40_s": sim40_s,
        "sim_settled_s": settled_s,
        "exact_vs_sim40": exact_s / sim40_s,
        "exact_vs_settled": exact_s / settled_s,
        "df_vs_settled": df_s / settled_s,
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
    figures.update(describing_function_speed())
    figures["table"] = accuracy_table()
    return figures
