"""Speed and accuracy of the exact methods for an axis with gear backlash.

Figures:

- ``orbit_s``: :func:`toolkit.analysis.backlash_orbit.backlash_orbit` of the PI-controlled
  mass behind a gear with backlash (the "unit" loop of
  tests/analysis/test_backlash_orbit.py), from a 10 s settling run, median of repeats, s;
- ``reference_s``: the event-driven DOP853 integration of the same loop at rtol 1e-12
  over 60 s (the test's reference, which needs the transient to die out), s;
- ``orbit_speedup_vs_dop853``: their ratio (target);
- ``period_relative_difference``: the two periods' relative difference;
- ``pair_simulation_s`` and ``pair_events``: the exact run of the counter-torqued
  two-drive azimuth of tests/design/test_backlash_pair.py under its designed dither
  (4 s, nominal friction), s and events.
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

# ratios of the same run: the exact orbit against the event-driven integration it
# replaces; an absolute bound on the accuracy of the period
TARGETS = {"orbit_speedup_vs_dop853": (">=", 10.0),
           "period_relative_difference": ("<=", 1e-9)}

REPEATS = 5


def run() -> dict:
    root = Path(__file__).resolve().parents[1]
    sys.path.insert(0, str(root / "tests" / "analysis"))
    sys.path.insert(0, str(root / "tests" / "design"))
    from test_backlash_orbit import CASES, _reference_period
    from test_backlash_pair import RATE, TC, TS, _axis

    from toolkit.analysis.backlash import Drive, GearedAxis, Servo, simulate_backlash
    from toolkit.analysis.backlash_orbit import backlash_orbit
    from toolkit.design.choice import select_dither
    from toolkit.friction.karnopp import Karnopp

    Jm, J, k, c, b, kp, ki, kv = CASES["unit"]
    times = []
    for _ in range(REPEATS):
        axis = GearedAxis(drives=[Drive(inertia=Jm, stiffness=k, play=b, damping=c)],
                          inertia=J, servo=Servo(kp=kp, ki=ki, kv=kv))
        x0 = axis.initial_state(theta=5 * b, deltas=[-5 * b])
        t0 = time.perf_counter()
        orbit = backlash_orbit(axis, x0=x0, settle=10.0)
        times.append(time.perf_counter() - t0)
    orbit_s = statistics.median(times)
    t0 = time.perf_counter()
    periods = _reference_period(Jm, J, k, c, b, kp, ki, kv, t_end=60.0, x0=x0)
    reference_s = time.perf_counter() - t0
    diff = abs(orbit.period - periods[-1]) / orbit.period
    print(f"exact orbit {orbit_s:.4f} s, period {orbit.period:.13f} s; DOP853 "
          f"{reference_s:.3f} s, period {periods[-1]:.13f} s; relative difference "
          f"{diff:.2e}")

    design = select_dither(_axis().linear_plant(), Karnopp(TC, TS, 1e-9), rate=RATE)
    t0 = time.perf_counter()
    run_ = simulate_backlash(_axis(dither=(design.amplitude, design.frequency)), t_end=4.0)
    pair_s = time.perf_counter() - t0
    print(f"two-drive azimuth, dither {design.amplitude:.4g} rad/s at "
          f"{design.frequency:.4g} Hz: 4 s exactly in {pair_s:.3f} s, "
          f"{len(run_.times)} events")
    return {"orbit_s": orbit_s, "reference_s": reference_s,
            "orbit_speedup_vs_dop853": reference_s / orbit_s,
            "period_relative_difference": diff, "pair_simulation_s": pair_s,
            "pair_events": len(run_.times), "orbit_period_s": orbit.period,
            "dither_frequency_hz": design.frequency}
