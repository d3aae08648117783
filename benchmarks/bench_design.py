"""select_dither against the smallest simulated sweep that finds as good a dither,
measured side by side in the same run, both searching the same feasible set.

On the GBT model (16 states) tracking at 0.3 mdeg/s:

- ``select_s``: ``select_dither`` warm (its no-dither check and its frequency search
  included), median of 9 calls (``select_min_s`` the fastest);
- the feasible set: the (frequency, amplitude) points where every constraint of the
  design holds (breakaway with its margin, quench margin, linear band, structure,
  settling, delivery, drive limit, sampling), evaluated the way the design evaluates them
  (:meth:`toolkit.design.selection.DitherPredictor.evaluate` with the design's own settings),
  inside the ranges the design searches: frequencies from ``min_mode_ratio`` times
  the highest structural mode to ``sample_rate / samples_per_period``, amplitudes from
  half the smallest breakaway amplitude to 30 times the largest. A map of it on a fine
  grid (``FEASIBLE_MAP`` frequencies x amplitudes) gives its frequency range and, at
  each frequency, its amplitude range. An engineer sweeping by simulation searches that
  set too: the design may not choose a dither outside it (on the GBT model the delivery
  constraint ends it where the rate loop has rolled off, far below the sampling
  limit), however small the simulated error there;
- the sweep: the reference simulator under the paper's run
  (:data:`toolkit.simulation.protocol.PAPER_RUN`: 40 s from rest, the dither switched on at t = 0,
  largest absolute cross-elevation error in the window 35-40 s, the protocol of
  :func:`toolkit.design.validation.validate`) at the step that resolves the dither
  (``STEPS_PER_PERIOD`` = 320.618 steps per dither period, so each frequency has its
  own step), on 2 worker threads. An ``n_f x n_a`` sweep takes ``n_f`` frequencies
  geometrically across the feasible frequency range and, at each, ``n_a`` amplitudes
  geometrically across that frequency's feasible amplitudes (one point: the range's
  geometric centre); every point is checked feasible;
- ``optimum_mdeg``: the simulated optimum, the smallest simulated error of every
  feasible point simulated in this run (a 5 x 9 reference sweep, 9 amplitudes around
  the design's choice at its frequency, the design's choice, and every candidate
  sweep's points);
- the smallest sweep: candidate sweeps in order of their number of cases (then of
  fewer frequencies), up to 4 x 12; the first whose best point is within 1.5 x of the
  optimum is the smallest sweep that lands, and it is run 5 more times, each timed as
  a whole: ``sweep_s`` is their median (the feasibility map is the design's own work
  and is not counted in it);
- ``sweep_over_select``: the design's speed-up over that sweep, measured side by side:
  5 rounds, each of 3 warm ``select_dither`` calls (their median) and one run of the
  sweep, seconds apart (this machine's speed drifts over minutes); the median over the
  rounds of sweep time / select time (each round's ratio is recorded).

The design's own choice is simulated too (``design_error_mdeg``,
``design_over_optimum``): how far from the simulated optimum of the same feasible set
the linear analysis lands.
"""

from __future__ import annotations

import statistics
import time
import warnings

import numpy as np

from toolkit.simulation.protocol import PAPER_RUN

# the ratio to the sweep is the target that matters; ``select_s < 0.1`` (warm, 16 states)
# is the one absolute bound, a figure of an idle machine
TARGETS = {"sweep_over_select": (">=", 10.0), "select_s": ("<", 0.1)}

RATE_MDEG = 0.3
LANDING = 1.5  #: a sweep lands when its best error is within this factor of the optimum
MAX_GRID = (4, 12)  #: largest candidate sweep (frequencies, amplitudes)
FEASIBLE_MAP = (200, 400)  #: fine grid mapping the feasible set (frequencies, amplitudes)
DURATION, WINDOW, RAMP = PAPER_RUN.duration, PAPER_RUN.window, PAPER_RUN.ramp
SELECT_CALLS, SWEEP_RUNS, SELECT_PER_ROUND = 9, 5, 3

#: what the sweep searches, for the printed output and the record
SWEEP_SET = ("the design's feasible set: every constraint of select_dither (breakaway, "
             "quench, linear_band, structure, settling, delivery, drive, sampling) holds, "
             "evaluated by "
             "DitherPredictor.evaluate with the design's settings")


def _grid(lo: float, hi: float, n: int) -> np.ndarray:
    return np.array([np.sqrt(lo * hi)]) if n == 1 else np.geomspace(lo, hi, n)


class FeasibleSet:
    """The design's feasible (frequency, amplitude) set, mapped on a fine grid.

    ``frequency_range`` spans the fine frequencies at which some amplitude is feasible;
    :meth:`amplitude_range` gives, at a frequency, the smallest and largest feasible
    fine amplitude there; :meth:`feasible` evaluates points exactly.
    """

    def __init__(self, predictor, f_range, a_range):
        self.predictor = predictor
        self.amplitudes = np.geomspace(*a_range, FEASIBLE_MAP[1])
        freqs = np.geomspace(*f_range, FEASIBLE_MAP[0])
        rows = predictor.evaluate(self.amplitudes, freqs).feasible.any(axis=1)
        if not rows.any():
            raise RuntimeError("the design has no feasible point in its own ranges")
        self.frequency_range = (float(freqs[rows].min()), float(freqs[rows].max()))
        self.map_frequencies = int(rows.sum())
        self._feasible_freqs = freqs[rows]
        self._amps: dict[float, tuple[float, float]] = {}

    def amplitude_range(self, f: float) -> tuple[float, float]:
        if f not in self._amps:
            ok = self.predictor.evaluate(self.amplitudes, [f]).feasible[0]
            if not ok.any():
                raise RuntimeError(f"no feasible amplitude at {f:g} Hz")
            # the ends checked alone: on the fine map the settling bound is interpolated
            # between gains, and an end on that bound can fall just outside it
            idx = np.flatnonzero(ok)
            lo, hi = int(idx[0]), int(idx[-1])
            while lo < hi and not self.feasible(f, [self.amplitudes[lo]])[0]:
                lo += 1
            while hi > lo and not self.feasible(f, [self.amplitudes[hi]])[0]:
                hi -= 1
            self._amps[f] = (float(self.amplitudes[lo]), float(self.amplitudes[hi]))
        return self._amps[f]

    def feasible(self, f: float, amps) -> np.ndarray:
        return np.asarray(self.predictor.evaluate(np.asarray(amps, float), [f]).feasible[0])

    def sweep(self, nf: int, na: int) -> list[tuple[float, float]]:
        """The points of an ``nf x na`` sweep of the set (each checked feasible)."""
        pts = []
        for f in _grid(*self.frequency_range, nf):
            # the set need not be connected in frequency (a drive mode can exclude a
            # band): each grid frequency snaps to the nearest fine one with a feasible
            # amplitude
            ff = self._feasible_freqs
            f = float(ff[np.argmin(np.abs(np.log(ff / f)))])
            amps = _grid(*self.amplitude_range(f), na)
            if not self.feasible(f, amps).all():
                raise RuntimeError(f"a sweep point at {f:g} Hz is outside the feasible set")
            pts += [(f, float(a)) for a in amps]
        return pts


def run() -> dict:
    from toolkit.core.units import DEG, MDEG
    from toolkit.design.selection import DitherPredictor, select_dither
    from toolkit.design.validation import STEPS_PER_PERIOD
    from toolkit.friction.dither import Dither
    from toolkit.models.telescope import gbt
    from toolkit.simulation.simulator import simulate_batch
    from toolkit.simulation.steps import StepWarning

    m = gbt()
    rate = RATE_MDEG * MDEG
    d = select_dither(m, rate=rate)  # warm-up (imports, generated code)
    times = []
    for _ in range(SELECT_CALLS):
        t0 = time.perf_counter()
        d = select_dither(m, rate=rate)
        times.append(time.perf_counter() - t0)
    select_s = statistics.median(times)

    # the design's ranges (its candidate frequencies span them; its coarse amplitude
    # grid spans half the smallest breakaway amplitude to 30 times the largest)
    pred = DitherPredictor(m, rate=rate, settings=d.settings)
    f_lo, f_hi = float(pred.frequencies[0]), float(pred.frequencies[-1])
    d_break = pred.breakaway_amplitudes()
    a_lo, a_hi = 0.5 * float(d_break.min()), 30.0 * float(d_break.max())
    fset = FeasibleSet(pred, (f_lo, f_hi), (a_lo, a_hi))
    if not fset.feasible(d.frequency, [d.amplitude]).all():
        raise RuntimeError("the design's own choice is outside its feasible set")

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
                summ = simulate_batch(m.plant, cases, DURATION, dt=1.0 / (STEPS_PER_PERIOD * f),
                                      friction=m.friction, summary=WINDOW, workers=2)
            for a, e in zip(amps, summ.max_abs("cross_elevation_error"), strict=True):
                errors[(f, a)] = float(e)
        return time.perf_counter() - t0

    def missing(points):
        return [p for p in points if (float(p[0]), float(p[1])) not in errors]

    design_point = (float(d.frequency), float(d.amplitude))
    simulate([design_point])  # compiles the kernel (cached on disk)
    design_error = errors[design_point]
    around = d.amplitude * np.geomspace(0.25, 4.0, 9)
    around = around[fset.feasible(d.frequency, around)]
    simulate(missing(fset.sweep(5, 9) + [(d.frequency, a) for a in around]))

    shapes = sorted(((nf, na) for nf in range(1, MAX_GRID[0] + 1)
                     for na in range(1, MAX_GRID[1] + 1) if nf * na >= 2),
                    key=lambda s: (s[0] * s[1], s[0]))

    def best(shape):
        return min(errors[p] for p in fset.sweep(*shape))

    # grow the candidates until one lands; the optimum can only fall as points are
    # added, so the first candidate (in order) that lands at the final optimum counts
    landed, tried = None, 0
    while landed is None and tried < len(shapes):
        simulate(missing(fset.sweep(*shapes[tried])))
        tried += 1
        optimum = min(errors.values())
        landed = next((s for s in shapes[:tried] if best(s) <= LANDING * optimum), None)
    optimum = min(errors.values())
    at_optimum = min(errors, key=errors.get)
    figures = {
        "sweep_set": SWEEP_SET,
        "select_s": select_s,
        "select_min_s": min(times),
        "chosen_amplitude_deg_s": d.amplitude / DEG,
        "chosen_frequency_hz": d.frequency,
        "design_error_mdeg": design_error / MDEG,
        "optimum_mdeg": optimum / MDEG,
        "optimum_frequency_hz": at_optimum[0],
        "optimum_amplitude_deg_s": at_optimum[1] / DEG,
        "design_over_optimum": design_error / optimum,
        "points_simulated": len(errors),
        "design_frequency_range_hz": f"{f_lo:.4g} - {f_hi:.4g}",
        "design_amplitude_range_deg_s": f"{a_lo / DEG:.4g} - {a_hi / DEG:.4g}",
        "feasible_frequency_range_hz": (f"{fset.frequency_range[0]:.4g} - "
                                        f"{fset.frequency_range[1]:.4g}"),
        "feasible_map": f"{FEASIBLE_MAP[0]} x {FEASIBLE_MAP[1]} (frequencies x amplitudes)",
        "candidates_tried": tried,
    }
    if landed is None:
        figures["sweep_grid"] = f"none up to {MAX_GRID[0]} x {MAX_GRID[1]}"
        landed = MAX_GRID
    else:
        figures["sweep_grid"] = f"{landed[0]} x {landed[1]}"
    nf, na = landed
    pts = fset.sweep(nf, na)
    found = {p: errors[p] for p in pts}
    # the smallest landing sweep, each run timed as a whole, in rounds with the design
    # (SELECT_PER_ROUND calls of select_dither before each sweep), so that each ratio is
    # of times seconds apart: this machine's speed drifts over minutes
    sweep_times, round_select, ratios = [], [], []
    for _ in range(SWEEP_RUNS):
        sel = []
        for _ in range(SELECT_PER_ROUND):
            t0 = time.perf_counter()
            select_dither(m, rate=rate)
            sel.append(time.perf_counter() - t0)
        for p in pts:
            del errors[p]
        sweep_times.append(simulate(pts))
        assert all(errors[p] == e for p, e in found.items())  # the simulator is deterministic
        round_select.append(statistics.median(sel))
        ratios.append(sweep_times[-1] / round_select[-1])
    sweep_s = statistics.median(sweep_times)
    lo, hi = fset.amplitude_range(pts[0][0])
    figures.update(
        sweep_cases=nf * na,
        sweep_frequencies_hz=", ".join(f"{f:.4g}" for f in dict.fromkeys(p[0] for p in pts)),
        sweep_best_mdeg=min(found.values()) / MDEG,
        sweep_s=sweep_s,
        sweep_min_s=min(sweep_times),
        select_in_rounds_s=statistics.median(round_select),
        sweep_over_select_rounds=", ".join(f"{r:.3g}" for r in ratios),
        sweep_over_select=statistics.median(ratios),
    )
    print(f"  sweep searches {SWEEP_SET}")
    print(f"  (feasible amplitudes at {pts[0][0]:.4g} Hz: {lo / DEG:.4g} - {hi / DEG:.4g} "
          f"deg/s)")
    for k, v in figures.items():
        if k == "sweep_set":
            continue
        print(f"  {k:28s} {v:.4g}" if isinstance(v, float) else f"  {k:28s} {v}")
    return figures


if __name__ == "__main__":
    run()
