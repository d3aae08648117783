"""select_dither against the smallest simulated sweep that finds as good a dither,
measured side by side in the same run.

On the GBT model (16 states) tracking at 0.3 mdeg/s:

- ``select_s``: ``select_dither`` warm (its no-dither check and its frequency search
  included), median of 7 calls;
- the sweep it replaces: the reference simulator (40 s from rest, dither ramped in over
  5 s, largest absolute cross-elevation error in the window 35-40 s, the protocol of
  :func:`toolkit.validation.validate`) at the step that resolves the dither
  (``STEPS_PER_PERIOD`` = 320.618 steps per dither period, so each frequency has its
  own step), on 2 worker threads, over the ranges the design searches: frequencies from
  ``min_mode_ratio`` times the highest structural mode to ``sample_rate /
  samples_per_period``, amplitudes over the design's own grid (half the smallest
  breakaway amplitude to 30 times the largest). An ``n_f x n_a`` sweep takes the
  geometric grid of ``n_f`` frequencies and ``n_a`` amplitudes across those ranges
  (one point: the range's geometric centre);
- ``optimum_m``: the simulated optimum, the smallest simulated error of every point
  simulated in this run (a 5 x 9 reference grid over the ranges, 9 amplitudes around the
  design's choice at its frequency, and every candidate sweep's points);
- the smallest sweep: candidate grids in order of their number of cases (then of fewer
  frequencies), up to 4 x 12; the first whose best point is within 1.5 x of the
  optimum is the smallest sweep that lands, and it is run once more, timed as a whole:
  ``sweep_s``;
- ``sweep_over_select``: ``sweep_s / select_s``, the design's speed-up over that sweep.

The design's own choice is simulated too (``design_error_mdeg``,
``design_over_optimum``): how far from the simulated optimum the linear analysis lands.
The sweep searches the whole box, with none of the design's constraints (delivery,
linear band, sampling), so its optimum may lie where the design refuses to go
(``optimum_frequency_hz``, ``optimum_amplitude_deg_s`` say where it is).
"""

from __future__ import annotations

import statistics
import time
import warnings

import numpy as np

# the ratio to the sweep is the target that matters; ``select_s < 0.1`` (warm, 16 states)
# is the one absolute bound, a figure of an idle machine
TARGETS = {"sweep_over_select": (">=", 10.0), "select_s": ("<", 0.1)}

RATE_MDEG = 0.3
LANDING = 1.5  #: a sweep lands when its best error is within this factor of the optimum
MAX_GRID = (4, 12)  #: largest candidate sweep (frequencies, amplitudes)
DURATION, WINDOW, RAMP = 40.0, (35.0, 40.0), 5.0


def _grid(lo: float, hi: float, n: int) -> np.ndarray:
    return np.array([np.sqrt(lo * hi)]) if n == 1 else np.geomspace(lo, hi, n)


def run() -> dict:
    from toolkit.design import select_dither
    from toolkit.dither import Dither
    from toolkit.simulate import simulate_batch
    from toolkit.steps import StepWarning
    from toolkit.telescope import gbt
    from toolkit.units import DEG, MDEG
    from toolkit.validation import STEPS_PER_PERIOD

    m = gbt()
    rate = RATE_MDEG * MDEG
    d = select_dither(m, rate=rate)  # warm-up (imports, generated code)
    times = []
    for _ in range(7):
        t0 = time.perf_counter()
        d = select_dither(m, rate=rate)
        times.append(time.perf_counter() - t0)
    select_s = statistics.median(times)

    from toolkit.design import structural_mode_frequency

    f_lo = d.settings.min_mode_ratio * structural_mode_frequency(m)[0]
    f_hi = (d.settings.sample_rate or m.sample_rate) / d.settings.samples_per_period
    # the design's amplitude range: its coarse grid spans it (reason: "... x N amplitudes")
    from toolkit.averaged import as_loop, exogenous_vector
    from toolkit.design import _Predictor

    loop = as_loop(m)
    pred = _Predictor(loop, m.friction.Tc, m.friction.Ts, exogenous_vector(loop, rate),
                      np.geomspace(f_lo, f_hi, 25), "sine")
    d_break = pred.torque_required / pred.blocked_torque_per_unit()
    a_lo, a_hi = 0.5 * d_break.min(), 30.0 * d_break.max()

    errors: dict[tuple[float, float], float] = {}

    def simulate(points) -> float:
        """Simulate (f, a) points (one batch per frequency, its resolving step);
        returns the wall time and fills ``errors``."""
        by_f: dict[float, list[float]] = {}
        for f, a in points:
            by_f.setdefault(float(f), []).append(float(a))
        t0 = time.perf_counter()
        for f, amps in by_f.items():
            cases = [{"inputs": {"rate": rate, "dither": Dither(a, f, ramp=RAMP)}}
                     for a in amps]
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", StepWarning)
                summ = simulate_batch(m.plant, cases, DURATION, 1.0 / (STEPS_PER_PERIOD * f),
                                      friction=m.friction, summary=WINDOW, workers=2)
            for a, e in zip(amps, summ.max_abs("cross_elevation_error"), strict=True):
                errors[(f, a)] = float(e)
        return time.perf_counter() - t0

    def missing(points):
        return [p for p in points if (float(p[0]), float(p[1])) not in errors]

    simulate([(d.frequency, d.amplitude)])  # compiles the kernel (cached on disk)
    design_error = errors[(float(d.frequency), float(d.amplitude))]
    reference = [(f, a) for f in _grid(f_lo, f_hi, 5) for a in _grid(a_lo, a_hi, 9)]
    reference += [(d.frequency, a) for a in d.amplitude * np.geomspace(0.25, 4.0, 9)]
    simulate(missing(reference))

    shapes = sorted(((nf, na) for nf in range(1, MAX_GRID[0] + 1)
                     for na in range(1, MAX_GRID[1] + 1) if nf * na >= 2),
                    key=lambda s: (s[0] * s[1], s[0]))

    def points(nf, na):
        return [(f, a) for f in _grid(f_lo, f_hi, nf) for a in _grid(a_lo, a_hi, na)]

    def best(shape):
        return min(errors[(float(f), float(a))] for f, a in points(*shape))

    # grow the candidates until one lands; the optimum can only fall as points are
    # added, so the first candidate (in order) that lands at the final optimum counts
    landed, tried = None, 0
    while landed is None and tried < len(shapes):
        simulate(missing(points(*shapes[tried])))
        tried += 1
        optimum = min(errors.values())
        landed = next((s for s in shapes[:tried] if best(s) <= LANDING * optimum), None)
    optimum = min(errors.values())
    figures = {
        "select_s": select_s,
        "select_min_s": min(times),
        "chosen_amplitude_deg_s": d.amplitude / DEG,
        "chosen_frequency_hz": d.frequency,
        "design_error_mdeg": design_error / MDEG,
        "optimum_mdeg": optimum / MDEG,
        "optimum_frequency_hz": min(errors, key=errors.get)[0],
        "optimum_amplitude_deg_s": min(errors, key=errors.get)[1] / DEG,
        "design_over_optimum": design_error / optimum,
        "points_simulated": len(errors),
        "frequency_range_hz": f"{f_lo:.4g} - {f_hi:.4g}",
        "amplitude_range_deg_s": f"{a_lo / DEG:.4g} - {a_hi / DEG:.4g}",
        "candidates_tried": tried,
    }
    if landed is None:
        figures["sweep_grid"] = f"none up to {MAX_GRID[0]} x {MAX_GRID[1]}"
        landed = MAX_GRID
    else:
        figures["sweep_grid"] = f"{landed[0]} x {landed[1]}"
    nf, na = landed
    pts = points(nf, na)
    errors_before = dict(errors)
    for p in pts:
        errors.pop((float(p[0]), float(p[1])), None)
    sweep_s = simulate(pts)  # the smallest landing sweep, timed as one run
    for key, val in errors_before.items():
        if key in errors:
            assert errors[key] == val  # the simulator is deterministic
    figures.update(
        sweep_cases=nf * na,
        sweep_best_mdeg=min(errors[(float(f), float(a))] for f, a in pts) / MDEG,
        sweep_s=sweep_s,
        sweep_over_select=sweep_s / select_s,
    )
    for k, v in figures.items():
        print(f"  {k:24s} {v:.4g}" if isinstance(v, float) else f"  {k:24s} {v}")
    return figures


if __name__ == "__main__":
    run()
