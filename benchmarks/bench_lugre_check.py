"""The undithered check with a LuGre law: whether the axis needs a dither at all
(:func:`toolkit.design.choice.dither_needed` with the law, which shoots on the LuGre
loop's smooth flow, :func:`toolkit.analysis.bristle.predict_bristle`).

- ``gbt_5um_s``: the GBT-like model (16 states) with a 5 um LuGre contact
  (:func:`toolkit.friction.laws.lugre_gbt_like`) at 0.3 mdeg/s, where the loop settles
  to steady sliding: the settling run is all of it (median of three calls, warm, one
  thread);
- ``axis15_5um_s``: the same on the 15-m, 250 Hz axis of the design's family
  (tests/design/family.py, 12 states) at 0.05 mdeg/s;
- the verdicts, so that a faster check that says something else shows.

Target: the GBT-like check in under 3 s (it took 8.0 s at a load of about 2 before the
settling run was given the flow's Jacobian and a step set by its error control alone,
and 0.9-1.3 s after, measured the same hour).
"""

from __future__ import annotations

import statistics
import time

TARGETS = {"gbt_5um_s": ("<", 3.0)}


def _timed(key: str, rate: float) -> tuple[float, str]:
    from tests.design.family import build
    from toolkit.design.choice import dither_needed

    model, law = build(key)
    dither_needed(model, law, rate=rate)  # warm: imports and compiled kernels
    times, verdict = [], ""
    for _ in range(3):
        t = time.perf_counter()
        _, verdict = dither_needed(model, law, rate=rate)
        times.append(time.perf_counter() - t)
    return statistics.median(times), verdict


def run() -> dict:
    from toolkit.core.units import MDEG

    gbt_s, gbt_verdict = _timed("gbt-lugre-5um", 0.3 * MDEG)
    small_s, small_verdict = _timed("15m-250Hz-lugre", 0.05 * MDEG)
    return {"gbt_5um_s": gbt_s, "gbt_5um_verdict": gbt_verdict,
            "axis15_5um_s": small_s, "axis15_5um_verdict": small_verdict}


if __name__ == "__main__":
    print(run())
