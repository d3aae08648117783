"""The default dithered step with the events located, against finer steps, on the family
of axes that are not the GBT model (tests/design/family.py).

With the events located inside the steps (the simulator's default) the default step is
rule 1 of :mod:`toolkit.simulation.steps` alone, :data:`STEPS_PER_PERIOD` steps per
dither period; the band-ratio rule 2 is for the law with its events at the step
boundaries. Per axis, at its nominal design (``select_dither``, the axis's law and
tracking rate) and under the paper's protocol (:data:`toolkit.simulation.protocol.
PAPER_RUN`: 40 s from rest, max absolute cross-elevation error over 35-40 s), the chosen
dither is simulated at 160.618 steps per period (half the default), at the default, at
the step both rules would give (``events=False``'s rule, ``rule2_n``) and at half of that
(``fine_n``, the reference). Figures per axis: the errors (udeg), the stuck fractions
and the time of one run at the default and at the two-rule step.

``worst_change``: the largest ``|default / two-rule - 1|`` over the axes, what leaving
rule 2 out moves the error by (target <= 0.05, the few per cent the quantity itself
moves by, see the module docstring of :mod:`toolkit.simulation.steps`);
``worst_default_deviation`` and ``worst_rule2_deviation``: the largest
``|step / reference - 1|`` of each; ``speedup``: the total run time at the two-rule
step over the total at the default.
"""

from __future__ import annotations

import time
import warnings

import numpy as np

from toolkit.core.units import MDEG
from toolkit.simulation.protocol import PAPER_RUN

TARGETS = {"worst_change": ("<=", 0.05)}

HALF = 160.0 + (5.0 ** 0.5 - 1.0) / 2.0  #: half the default's steps per period


def _run(model, law, rate, dither, n):
    from toolkit.simulation.simulator import simulate_batch

    dt = 1.0 / (n * dither.frequency)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        t = time.perf_counter()
        s = simulate_batch(model.plant, [{"friction": law, "inputs": {"rate": rate,
                                                                       "dither": dither}}],
                           PAPER_RUN.duration, dt=dt, workers=1, summary=PAPER_RUN.window)
        el = time.perf_counter() - t
    return (float(s.max_abs("cross_elevation_error")[0]) / MDEG * 1e3,
            float(np.asarray(s.stuck_fraction)[0]), el)


def study(key: str) -> dict:
    """The figures of one axis of the family (module docstring)."""
    from tests.design.family import build, member
    from toolkit.design.selection import select_dither
    from toolkit.friction.dither import Dither
    from toolkit.simulation.steps import STEPS_PER_PERIOD, resolving_step

    m = member(key)
    model, law = build(key)
    law = model.friction if law is None else law
    d = select_dither(model, rate=m.rate, law=law, check_need=False)
    if not d.feasible:
        return {"axis": key, "feasible": False}
    dither = Dither(d.amplitude, d.frequency, "sine")
    inputs = {"rate": m.rate, "dither": dither}
    dt_default = resolving_step(model.plant, law, inputs=inputs)[0]
    dt_two = resolving_step(model.plant, law, inputs=inputs, events=False)[0]
    n_default, n_two = 1.0 / (dt_default * d.frequency), 1.0 / (dt_two * d.frequency)
    assert abs(n_default / STEPS_PER_PERIOD - 1.0) < 1e-9, (key, n_default)
    half, default = _run(model, law, m.rate, dither, HALF), \
        _run(model, law, m.rate, dither, n_default)
    two = default if n_two <= n_default * (1 + 1e-9) else _run(model, law, m.rate, dither,
                                                                  n_two)
    fine = _run(model, law, m.rate, dither, 2.0 * n_two + 0.3)
    return {"axis": key, "law": m.law, "feasible": True, "frequency_hz": d.frequency,
            "default_n": n_default, "rule2_n": n_two, "fine_n": 2.0 * n_two + 0.3,
            "half_udeg": half[0], "default_udeg": default[0], "rule2_udeg": two[0],
            "fine_udeg": fine[0], "default_stuck": default[1], "fine_stuck": fine[1],
            "default_run_s": default[2], "rule2_run_s": two[2],
            "change": default[0] / two[0] - 1.0,
            "default_deviation": default[0] / fine[0] - 1.0,
            "rule2_deviation": two[0] / fine[0] - 1.0}


def run() -> dict:
    from tests.design.family import FAMILY

    recs = [study(m.key) for m in FAMILY]
    ok = [r for r in recs if r["feasible"]]
    print(f"  {'axis':22s} {'N 2-rule':>9s} {'half':>9s} {'default':>9s} {'2-rule':>9s} "
          f"{'fine':>9s}  (udeg)  dev default / 2-rule")
    for r in ok:
        print(f"  {r['axis']:22s} {r['rule2_n']:9.1f} {r['half_udeg']:9.4f} "
              f"{r['default_udeg']:9.4f} {r['rule2_udeg']:9.4f} {r['fine_udeg']:9.4f}  "
              f"{r['default_deviation']:+.3f} / {r['rule2_deviation']:+.3f}")
    worst = max(abs(r["default_deviation"]) for r in ok)
    speed = sum(r["rule2_run_s"] for r in ok) / sum(r["default_run_s"] for r in ok)
    print(f"  worst |default / fine - 1| = {worst:.3f}; two-rule runs take {speed:.2f} x "
          f"the default's")
    change = max(abs(r["change"]) for r in ok)
    print(f"  worst |default / two-rule - 1| = {change:.3f}")
    return {"axes": recs, "worst_change": change, "worst_default_deviation": worst,
            "worst_rule2_deviation": max(abs(r["rule2_deviation"]) for r in ok),
            "speedup": speed}
