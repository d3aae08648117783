"""Speed of the Stribeck and LuGre simulation against the Karnopp kernel and scipy Radau.

Figures, all measured in the same run, in CPU time of the calling process (every call
here is single-threaded; CPU time keeps the ratios meaningful on a shared, loaded
machine), median of repeated warm calls:

- ``karnopp_ms``, ``stribeck_ms``, ``lugre_ms``: ``simulate()`` on the GBT-like model
  (``toolkit.models.telescope.gbt()``, 16 states), 40 s at dt = 1 ms, tracking 0.3 mdeg/s with
  the paper's 30 Hz, 0.18 deg/s dither (2 s ramp), with the model's Karnopp law, its
  Stribeck variant and its LuGre variant (``toolkit.friction.laws.lugre_gbt_like``; resolved
  without sub-steps at 1 ms). ``lugre_vs_karnopp`` = lugre_ms / karnopp_ms (target
  <= 3), ``stribeck_vs_karnopp`` likewise.
- ``radau_gbt_s_per_40s``: ``toolkit.simulation.simulate_laws.radau_reference`` (scipy Radau,
  analytic Jacobian, rtol = 1e-6) on the same GBT case with the LuGre law, timed over
  the first 2 s and scaled by 20 (conservative: the dither is still ramping in, so the
  solver steps less often than later); ``speedup_vs_radau`` = that / lugre_ms (target
  >= 100); ``radau_gbt_agreement``: the simulator's maximum cross-elevation error over
  1-2 s over Radau's.
- ``radau_tight_s``, ``radau_loose_s``: the same solver on the LuGre paper's PID
  hunting example, 110 s, at rtol = 1e-9 (the tests' reference) and rtol = 1e-6;
  ``lugre_example_ms``: the simulator on the same case at its documented step (1 ms,
  two sub-steps), ``speedup_vs_radau_tight`` and ``speedup_vs_radau_loose`` the ratios
  (recorded, no target: a 3-state plant leaves the solver little to do per step);
  ``period_error_simulator`` and ``period_error_loose``: their period errors against
  the tight solution.
"""

from __future__ import annotations

import statistics
import time

import numpy as np

TARGETS = {
    "lugre_vs_karnopp": ("<=", 3.0),
    "speedup_vs_radau": (">=", 100.0),
}


def _median_ms(fn, repeat=5):
    fn()  # warm: compilation and caches
    times = []
    for _ in range(repeat):
        t0 = time.process_time()
        fn()
        times.append(time.process_time() - t0)
    return 1e3 * statistics.median(times)


def _period(t, v):
    lev = 0.5 * v.max()
    i = np.nonzero((v[:-1] < lev) & (v[1:] >= lev))[0]
    tc = t[i] + (lev - v[i]) * (t[i + 1] - t[i]) / (v[i + 1] - v[i])
    return float(np.diff(tc).mean())


def run() -> dict:
    from toolkit.core.units import DEG, MDEG
    from toolkit.friction.dither import Dither
    from toolkit.friction.laws import lugre_canudas1995, lugre_gbt_like, stribeck_gbt_like
    from toolkit.models.examples import pid_mass
    from toolkit.models.telescope import gbt
    from toolkit.simulation.simulate_laws import radau_reference
    from toolkit.simulation.simulator import simulate

    model = gbt()
    inputs = {"rate": 0.3 * MDEG, "dither": Dither(0.18 * DEG, 30.0, ramp=2.0)}
    laws = {"karnopp": model.friction, "stribeck": stribeck_gbt_like(model),
            "lugre": lugre_gbt_like(model)}
    fig = {}
    for name, law in laws.items():
        fig[f"{name}_ms"] = _median_ms(
            lambda law=law: simulate(model.plant, law, 40.0, dt=1e-3, inputs=inputs))
        print(f"  GBT 40 s at 1 ms, {name}: {fig[f'{name}_ms']:.1f} ms", flush=True)
    fig["lugre_vs_karnopp"] = fig["lugre_ms"] / fig["karnopp_ms"]
    fig["stribeck_vs_karnopp"] = fig["stribeck_ms"] / fig["karnopp_ms"]
    print(f"  LuGre / Karnopp = {fig['lugre_vs_karnopp']:.2f}, Stribeck / Karnopp = "
          f"{fig['stribeck_vs_karnopp']:.2f}")
    t0 = time.process_time()
    sol, C, labels = radau_reference(model.plant, laws["lugre"], 2.0, inputs=inputs, rtol=1e-6,
                                     atol=1e-12)
    fig["radau_gbt_s_per_40s"] = 20.0 * (time.process_time() - t0)
    fig["speedup_vs_radau"] = 1e3 * fig["radau_gbt_s_per_40s"] / fig["lugre_ms"]
    tt = np.arange(1.0, 2.0, 1e-4)
    ref = np.abs(C @ sol.sol(tt)[:-1])[labels.index("cross_elevation_error")].max()
    r = simulate(model.plant, laws["lugre"], 2.0, dt=1e-3, inputs=inputs)
    got = np.abs(r.outputs["cross_elevation_error"][r.t >= 1.0]).max()
    fig["radau_gbt_agreement"] = float(got / ref)
    print(f"  GBT LuGre: Radau {fig['radau_gbt_s_per_40s']:.1f} s per 40 s, speed-up "
          f"{fig['speedup_vs_radau']:.0f}x; max cross-el error 1-2 s, simulator / Radau = "
          f"{fig['radau_gbt_agreement']:.4f}", flush=True)

    law = lugre_canudas1995()
    plant = pid_mass(m=1.0, kp=3.0, kd=6.0, ki=4.0)
    fig["lugre_example_ms"] = _median_ms(
        lambda: simulate(plant, law, 110.0, dt=1e-3, inputs={"setpoint": 1.0}))
    periods = {}
    for key, rtol, atol in (("tight", 1e-9, 1e-12), ("loose", 1e-6, 1e-9)):
        t0 = time.process_time()
        sol, C, labels = radau_reference(plant, law, 110.0, inputs={"setpoint": 1.0}, rtol=rtol,
                                         atol=atol)
        fig[f"radau_{key}_s"] = time.process_time() - t0
        tt = np.arange(60.0, 110.0, 1e-4)
        periods[key] = _period(tt, (C @ sol.sol(tt)[:-1])[labels.index("velocity")])
        fig[f"speedup_vs_radau_{key}"] = 1e3 * fig[f"radau_{key}_s"] / fig["lugre_example_ms"]
        print(f"  hunting example 110 s: Radau rtol={rtol:g} {fig[f'radau_{key}_s']:.2f} s, "
              f"simulator {fig['lugre_example_ms']:.1f} ms, speed-up "
              f"{fig[f'speedup_vs_radau_{key}']:.0f}x", flush=True)
    r = simulate(plant, law, 110.0, dt=1e-3, inputs={"setpoint": 1.0})
    w = r.t >= 60.0
    fig["period_error_simulator"] = _period(r.t[w], r.velocity[w]) / periods["tight"] - 1.0
    fig["period_error_loose"] = periods["loose"] / periods["tight"] - 1.0
    print(f"  period error vs tight Radau: simulator {fig['period_error_simulator']:.2e}, "
          f"loose Radau {fig['period_error_loose']:.2e}")
    return fig
