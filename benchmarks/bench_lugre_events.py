"""Cost of the second-order LuGre step with its velocity reversals located.

Figures, measured in the same run, in CPU time of the calling process (single-threaded
calls; CPU time keeps the ratio meaningful on a shared machine), medians over warm
rounds in which the two runs compared alternate (each ratio the median of the rounds'
ratios):

- ``boundary_ms``, ``located_ms``: ``simulate()`` on the GBT-like model
  (``toolkit.models.telescope.gbt()``, 16 states), 40 s at dt = 1 ms, tracking
  0.3 mdeg/s with the paper's 30 Hz, 0.18 deg/s dither (2 s ramp), with the model's
  LuGre variant (``toolkit.friction.laws.lugre_gbt_like``; no sub-steps at 1 ms), the
  first-order step of :mod:`toolkit.simulation.kernel_laws` (``events=False``) and the
  second-order step of :mod:`toolkit.simulation.kernel_lugre` (``events=True``).
  ``located_vs_boundary``: located over boundary (target <= 1.5).
  ``passes_per_step``: the second-order step's passes (Newton iterations,
  :mod:`toolkit.simulation.kernel_lugre`) per step in that run (``info[5]`` of its
  loop over the steps; recorded).
- ``pulled_boundary_ms``, ``pulled_located_ms``, ``pulled_located_vs_boundary``: the
  same on the LuGre paper's spring-pulled unit mass (2 states, 30 s at 0.1 ms, one
  sub-step; recorded, no target: on 2 states the law's passes weigh more against the
  step's few operations).
"""

from __future__ import annotations

import warnings

from benchmarks.bench_stribeck_events import located_pair

TARGETS = {"located_vs_boundary": ("<=", 1.5)}


def _passes_per_step(fn):
    """Passes per law step of the LuGre runs ``fn`` makes (the loop's ``info[5]``)."""
    from toolkit.simulation import simulate_laws

    runs = []
    inner = simulate_laws._run

    def counting(dfine, prog, nf, *args, **kwargs):
        out = inner(dfine, prog, nf, *args, **kwargs)
        runs.append((int(out.info[5]), nf))
        return out

    simulate_laws._run = counting
    try:
        fn()
    finally:
        simulate_laws._run = inner
    return sum(p for p, _ in runs) / sum(n for _, n in runs)


def run() -> dict:
    from toolkit.core.units import DEG, MDEG
    from toolkit.friction.dither import Dither
    from toolkit.friction.laws import lugre_canudas1995, lugre_gbt_like
    from toolkit.models.examples import pulled_mass
    from toolkit.models.telescope import gbt
    from toolkit.simulation.simulate_laws import simulate_law
    from toolkit.simulation.simulator import simulate

    warnings.simplefilter("ignore")  # the 1 ms step warns that it does not resolve the dither
    model = gbt()
    law = lugre_gbt_like(model)
    inputs = {"rate": 0.3 * MDEG, "dither": Dither(0.18 * DEG, 30.0, ramp=2.0)}
    fig = {}
    located_pair(fig, "", "GBT LuGre 40 s at 1 ms", lambda ev: simulate(
        model.plant, law, 40.0, dt=1e-3, inputs=inputs, events=ev))
    print(f"  located / boundary = {fig['located_vs_boundary']:.3f}")
    fig["passes_per_step"] = _passes_per_step(lambda: simulate(
        model.plant, law, 40.0, dt=1e-3, inputs=inputs, events=True))
    print(f"  passes per step: {fig['passes_per_step']:.3f}")
    plant, pl = pulled_mass(), lugre_canudas1995()
    located_pair(fig, "pulled_", "pulled mass LuGre 30 s at 0.1 ms", lambda ev: simulate_law(
        plant, pl, 30.0, dt=1e-4, inputs={"pull": 0.1}, substeps=1, events=ev), repeat=7)
    print(f"  pulled mass located / boundary = {fig['pulled_located_vs_boundary']:.3f}")
    return fig
