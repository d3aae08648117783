"""Speed of the GBT-like model: building it, and a 40 s tracking run at dt = 1 ms.

Figures (medians of repeated calls in this run):

- ``build_ms``: :func:`toolkit.models.telescope.gbt` including reading and checking the TOML
  file (its parse cache cleared before every call);
- ``build_cached_ms``: the same with the parsed file cached (what repeated calls cost);
- ``track_ms``: ``gbt().track(0.3 mdeg/s)``, 40 s at 1 ms without dither, warm (the
  compiled step loop already loaded), including the exact discretisation;
- ``track_dither_ms``: the same with the paper's 30 Hz, 0.18 deg/s dither;
- ``margins_ms``: :meth:`TelescopeModel.margins`;
- ``simulate_ms``: the floor, :func:`toolkit.simulation.simulator.simulate` of the model's plant and
  law for the same 40 s at 1 ms (no model around it), and ``track_over_simulate`` and
  ``build_over_track`` the ratios the targets bound (same run): the model adds little
  to the simulation, and building it costs less than one run.
"""

from __future__ import annotations

import statistics
import time

from toolkit.core.units import DEG, MDEG
from toolkit.friction.dither import Dither
from toolkit.models import axisfile, telescope
from toolkit.simulation.simulator import simulate

TARGETS = {"track_over_simulate": ("<=", 1.5), "build_over_track": ("<", 1.0)}


def _median_ms(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return 1e3 * statistics.median(times)


def _build_cold():
    axisfile._read_toml.cache_clear()
    return telescope.gbt()


def run() -> dict:
    model = telescope.gbt()
    model.track(0.3 * MDEG, duration=1.0)  # load the compiled loop
    dither = Dither(0.18 * DEG, 30.0, ramp=2.0)
    figures = {
        "build_ms": _median_ms(_build_cold, 21),
        "build_cached_ms": _median_ms(telescope.gbt, 21),
        "track_ms": _median_ms(lambda: model.track(0.3 * MDEG), 11),
        "track_dither_ms": _median_ms(lambda: model.track(0.3 * MDEG, dither=dither), 11),
        "margins_ms": _median_ms(model.margins, 3),
        "simulate_ms": _median_ms(lambda: simulate(model.plant, model.friction, 40.0, dt=1e-3,
                                                   inputs={"rate": 0.3 * MDEG}), 11),
        "states": model.plant.nstates,
        "steps": 40000,
    }
    figures["track_over_simulate"] = figures["track_ms"] / figures["simulate_ms"]
    figures["build_over_track"] = figures["build_ms"] / figures["track_ms"]
    for key, val in figures.items():
        print(f"  {key}: {val:.4g}" if isinstance(val, float) else f"  {key}: {val}")
    return figures


if __name__ == "__main__":
    run()
