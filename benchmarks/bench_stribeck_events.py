"""Cost of locating the Stribeck law's events inside the steps.

Figures, measured in the same run, in CPU time of the calling process (single-threaded
calls; CPU time keeps the ratio meaningful on a shared machine), medians over warm
rounds in which the two runs compared alternate (each ratio the median of the rounds'
ratios):

- ``boundary_ms``, ``located_ms``: ``simulate()`` on the GBT-like model
  (``toolkit.models.telescope.gbt()``, 16 states), 40 s at dt = 1 ms, tracking
  0.3 mdeg/s with the paper's 30 Hz, 0.18 deg/s dither (2 s ramp), with the model's
  Stribeck variant (``toolkit.friction.laws.stribeck_gbt_like``), its events at the
  step boundaries (``events=False``) and located inside the steps (``events=True``).
  ``located_vs_boundary``: located over boundary (target <= 1.5).
  ``karnopp_boundary_ms``: the same run with the model's Karnopp law at the step
  boundaries (the 16-state kernel of :mod:`toolkit.simulation.kernel`, timed after the
  two), and ``located_vs_karnopp_boundary`` = located_ms / karnopp_boundary_ms
  (recorded).
- ``pid_boundary_ms``, ``pid_located_ms``, ``pid_located_vs_boundary``: the same on
  the 3-state PID-positioned mass of tests/simulation/test_stribeck_events.py hunting
  for 60 s at 0.1 ms (recorded, no target: on 3 states the event location's fixed cost
  per event weighs more against the step's few operations).
"""

from __future__ import annotations

import statistics
import time
import warnings

TARGETS = {"located_vs_boundary": ("<=", 1.5)}


def _median_ms(fn, repeat=9):
    fn()  # warm: compilation and caches
    times = []
    for _ in range(repeat):
        t0 = time.process_time()
        fn()
        times.append(time.process_time() - t0)
    return 1e3 * statistics.median(times)


def _interleaved_ms(fa, fb, repeat=15):
    """Median times of ``fa`` and ``fb`` run in alternating rounds, and the median of
    the per-round ratios fb / fa (a shared machine's load moves both alike)."""
    fa()
    fb()
    ta, tb, ratios = [], [], []
    for _ in range(repeat):
        t0 = time.process_time()
        fa()
        t1 = time.process_time()
        fb()
        t2 = time.process_time()
        ta.append(t1 - t0)
        tb.append(t2 - t1)
        ratios.append((t2 - t1) / (t1 - t0))
    return 1e3 * statistics.median(ta), 1e3 * statistics.median(tb), statistics.median(ratios)


def located_pair(fig, prefix, label, run, *, repeat=15):
    """Time ``run(False)`` (the step-boundary loop) against ``run(True)`` (the located
    one) in alternating rounds (:func:`_interleaved_ms`), record them in ``fig`` as
    ``<prefix>boundary_ms``, ``<prefix>located_ms`` and ``<prefix>located_vs_boundary``,
    and print the two times under ``label``."""
    times = _interleaved_ms(lambda: run(False), lambda: run(True), repeat=repeat)
    for key, t in zip(("boundary_ms", "located_ms", "located_vs_boundary"), times,
                      strict=True):
        fig[prefix + key] = t
    for name, ev in (("boundary", False), ("located", True)):
        print(f"  {label}, events={ev}: {fig[f'{prefix}{name}_ms']:.1f} ms", flush=True)


def _pid_mass():
    import control as ct

    A = [[0, -1, 0], [0, 0, 1], [6.0, -4.0, -2.0]]
    B = [[0, 1], [0, 0], [1.0, 4.0]]
    C = [[0, 1, 0], [0, 0, 1]]
    return ct.ss(A, B, C, 0, inputs=["friction", "setpoint"],
                 outputs=["position", "velocity"], states=["z", "x", "v"])


def run() -> dict:
    from toolkit.core.units import DEG, MDEG
    from toolkit.friction.dither import Dither
    from toolkit.friction.laws import Stribeck, stribeck_gbt_like
    from toolkit.models.telescope import gbt
    from toolkit.simulation.simulator import simulate

    warnings.simplefilter("ignore")  # the 1 ms step warns that it does not resolve the dither
    model = gbt()
    law = stribeck_gbt_like(model)
    inputs = {"rate": 0.3 * MDEG, "dither": Dither(0.18 * DEG, 30.0, ramp=2.0)}
    fig = {}
    located_pair(fig, "", "GBT Stribeck 40 s at 1 ms", lambda ev: simulate(
        model.plant, law, 40.0, dt=1e-3, inputs=inputs, events=ev))
    fig["karnopp_boundary_ms"] = _median_ms(lambda: simulate(
        model.plant, model.friction, 40.0, dt=1e-3, inputs=inputs, events=False))
    print(f"  GBT Karnopp 40 s at 1 ms, events=False: {fig['karnopp_boundary_ms']:.1f} ms")
    fig["located_vs_karnopp_boundary"] = fig["located_ms"] / fig["karnopp_boundary_ms"]
    print(f"  located / boundary = {fig['located_vs_boundary']:.3f}, located / Karnopp "
          f"boundary = {fig['located_vs_karnopp_boundary']:.3f}")
    pid = _pid_mass()
    pl = Stribeck(Tc=1.0, Ts=1.5, vs=0.1, sigma2=0.2, vc=1e-9)
    located_pair(fig, "pid_", "PID mass Stribeck 60 s at 0.1 ms", lambda ev: simulate(
        pid, pl, 60.0, dt=1e-4, inputs={"setpoint": 1.0}, events=ev), repeat=7)
    print(f"  PID located / boundary = {fig['pid_located_vs_boundary']:.3f}")
    return fig
