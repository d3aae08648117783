"""Speed of the GBT-like model: building it, and a 40 s tracking run at dt = 1 ms.

Figures (medians of repeated calls in this run):

- ``build_ms``: :func:`toolkit.telescope.gbt` including reading and checking the TOML
  file (its parse cache cleared before every call);
- ``build_cached_ms``: the same with the parsed file cached (what repeated calls cost);
- ``track_ms``: ``gbt().track(0.3 mdeg/s)``, 40 s at 1 ms without dither, warm (the
  compiled step loop already loaded), including the exact discretisation;
- ``track_dither_ms``: the same with the paper's 30 Hz, 0.18 deg/s dither;
- ``margins_ms``: :meth:`TelescopeModel.margins`.
"""

from __future__ import annotations

import statistics
import time

from toolkit import telescope
from toolkit.dither import Dither
from toolkit.units import DEG, MDEG

TARGETS = {"build_ms": ("<", 50.0), "track_ms": ("<", 50.0)}


def _median_ms(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return 1e3 * statistics.median(times)


def _build_cold():
    telescope._load.cache_clear()
    return telescope.gbt()


def run() -> dict:
    model = telescope.gbt()
    model.track(0.3 * MDEG, duration=1.0)  # load the compiled loop
    dither = Dither(0.18 * DEG, 30.0, ramp=2.0)
    figures = {
        "build_ms": _median_ms(_build_cold, 21),
        "build_cached_ms": _median_ms(telescope.gbt, 21),
        "track_ms": _median_ms(lambda: model.track(0.3 * MDEG), 11),
        "track_dither_ms": _median_ms(lambda: model.track(0.3 * MDEG, dither), 11),
        "margins_ms": _median_ms(model.margins, 3),
        "states": model.plant.nstates,
        "steps": 40000,
    }
    for key, val in figures.items():
        print(f"  {key}: {val:.4g}" if isinstance(val, float) else f"  {key}: {val}")
    return figures


if __name__ == "__main__":
    run()
