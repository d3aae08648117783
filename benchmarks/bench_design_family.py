"""The design against the reference simulator on a family of axes that are not the GBT
model (tests/design/family.py), the built-in model and its stiff-drive variant.

Per axis, at its tracking rate and with its friction law (Karnopp, Stribeck or LuGre:
the simulator runs that law, the design gets it as ``law=``):

- the design (:func:`toolkit.design.selection.select_dither`): chosen amplitude and
  frequency, predicted maximum cross-elevation error, predicted quench amplitude
  (``DitherDesign.quench_amplitude`` at the chosen frequency: for the Karnopp and
  Stribeck laws the dwell rule's, the smallest amplitude whose predicted wheel is held
  at its reversals for at most 5 % of the period; for a LuGre law the presliding
  prediction's, where its slow loop turns stable) and the predicted error curve over
  the fine sweep;
- a fine simulated amplitude sweep at the chosen frequency and waveform
  (``FINE`` amplitudes from 1/8 to 4 times the chosen one) and a coarse free grid
  (``GRID`` frequencies from ``0.8`` times the structure limit, ``min_mode_ratio`` x
  the highest structural mode, to the sampling limit ``sample_rate / samples_per_period``,
  each with ``GRID`` amplitudes around the breakaway amplitude there), whatever the
  design's other constraints say;
- every run is the paper's protocol (:data:`toolkit.simulation.protocol.PAPER_RUN`:
  40 s from rest, dither on at t = 0, maximum absolute cross-elevation error over
  35-40 s) at the step that resolves the dither at that frequency (the design's
  amplitude's, or the grid's middle amplitude); one process, one thread;
- ``ratio_fine``: chosen simulated error over the fine sweep's minimum;
  ``ratio_grid``: over the minimum of every point simulated for the axis;
  ``quench_ratio``: predicted over simulated quench amplitude, the simulated quench
  being the smallest swept amplitude from which on the wheel never sticks for more
  than ``STICK_LIMIT`` of the window's steps (the dither's own reversals hold the
  simulated wheel for about one step each). A LuGre contact hardly sticks (its stuck
  fraction stays below the limit over the whole sweep on both LuGre axes), so for a
  LuGre law the simulated quench is where the slow cycle stops growing: the smallest
  amplitude of a ``SLOW``-point sweep at the chosen frequency (0.5-2 x the predicted
  quench) from which on the slow part of the cross-elevation error (averaged over a
  dither period) is not larger over 30-40 s than over 20-30 s (by more than
  ``SLOW_FLOOR``; ``slow_growth``).

The LuGre axes are designed with the presliding prediction (the default); they and the
axes with a LuGre contact studied apart (``tests.design.family.LUGRE_CHECKS``, recorded
as ``lugre_checks``) are designed again with it off (``lugre_presliding=False``,
recorded as ``lugre_presliding_off``).

Shorter runs do not give the same statistic: on the GBT model at the design's dither a
20 s run (window 15-20 s) gives 5 times the 40 s run's maximum (the slow start-up
transient), so every run is the paper's 40 s.

Simulated points are cached in a JSON file when ``DITHER_STUDY_CACHE`` names one (keyed
by the axis file, law, rate, dither and step); the figures are the same either way.
"""

from __future__ import annotations

import hashlib
import json
import os
import time
import warnings
from pathlib import Path

import numpy as np

from toolkit.core.units import DEG, MDEG
from toolkit.simulation.protocol import PAPER_RUN

FINE = 17  #: amplitudes of the fine sweep at the chosen frequency
QUENCH = 8  #: more amplitudes of that sweep, 0.7-1.4 x the predicted quench amplitude
GRID = 6  #: frequencies and amplitudes of the free grid
SLOW = 13  #: amplitudes (0.5-2 x the predicted quench; 1/16-0.5 x more where the slow
#: cycle decays at all of them) of a LuGre axis's slow-cycle sweep
#: growth of the slow part (30-40 s over 20-30 s) above 1 that counts as growing: where
#: the slow cycle has died out its ratio is 1.000 to 3 digits (the dither's ripple left
#: in the one-period average; 15-m LuGre axis, 0.044-0.12 deg/s at 18 Hz)
SLOW_FLOOR = 0.01
STICK_LIMIT = 0.05  #: stuck fraction of the window below which the stick-slip is quenched
TARGET = 1.5  #: the design's promise: within 1.5 x of the simulated minimum
QUENCH_TOLERANCE = 0.25  #: predicted quench amplitude within 25 % of the simulated

#: the promise on every axis (the LuGre axes' quench, measured by the slow cycle's
#: growth since the contact hardly sticks, is recorded apart: ``worst_quench_error_lugre``;
#: the axes with a LuGre contact studied apart: ``worst_ratio_lugre_checks``)
TARGETS = {"worst_ratio_fine": ("<=", TARGET), "worst_ratio_grid": ("<=", TARGET),
           "worst_quench_error": ("<=", QUENCH_TOLERANCE),
           "worst_quench_error_lugre": ("<=", QUENCH_TOLERANCE),
           "worst_ratio_lugre_checks": ("<=", TARGET)}


class _Cache:
    def __init__(self, path):
        self.path = None if path is None else Path(path)
        self.data = {}
        if self.path is not None and self.path.is_file():
            self.data = json.loads(self.path.read_text())

    def save(self):
        if self.path is not None:
            tmp = self.path.with_suffix(".tmp")
            tmp.write_text(json.dumps(self.data))
            tmp.replace(self.path)


def _key(member, amp, freq, dt) -> str:
    h = hashlib.sha256(f"{member.toml}|{member.law}|{member.rate!r}".encode()).hexdigest()
    return f"{member.key}|{h[:12]}|{amp:.9e}|{freq:.9e}|{dt:.9e}"


def simulate_points(member, model, law, points, *, cache: _Cache, dt_of) -> list:
    """``[(max |xel|, max |el|, stuck fraction)]`` of each ``(amplitude, frequency)``
    point (amplitude 0: no dither, 1 ms step) under the paper's protocol."""
    from toolkit.friction.dither import Dither
    from toolkit.simulation.simulator import simulate_batch

    out = [None] * len(points)
    todo = {}
    for i, (a, f) in enumerate(points):
        dt = 1e-3 if a == 0 else dt_of(f)
        k = _key(member, a, f, dt)
        if k in cache.data:
            out[i] = cache.data[k]
        else:
            todo.setdefault(dt, []).append((i, a, f, k))
    fr = model.friction if law is None else law
    for dt, items in todo.items():
        cases = [{"inputs": {"rate": member.rate} if a == 0 else
                  {"rate": member.rate, "dither": Dither(float(a), float(f), "sine")}}
                 for _, a, f, _ in items]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            s = simulate_batch(model.plant, cases, PAPER_RUN.duration, dt=dt, workers=1,
                               friction=fr, summary=PAPER_RUN.window)
        xel = s.max_abs("cross_elevation_error")
        el = s.max_abs("elevation_error")
        st = np.asarray(s.stuck_fraction)
        for j, (i, _, _, k) in enumerate(items):
            out[i] = cache.data[k] = [float(xel[j]), float(el[j]), float(st[j])]
        cache.save()
    return out


def _step_of(model, law, rate, amp_of):
    from toolkit.friction.dither import Dither
    from toolkit.simulation import steps as _steps

    memo = {}

    def dt_of(f):
        if f not in memo:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                memo[f] = _steps.step_for(model.plant, model.friction if law is None else law,
                                          dt=None, inputs={"rate": rate, "dither": Dither(
                                              float(amp_of(f)), float(f), "sine")})
        return memo[f]
    return dt_of


def simulated_quench(amps, stuck) -> float:
    """Smallest swept amplitude from which on every larger one has a stuck fraction
    below :data:`STICK_LIMIT` (NaN when even the largest sticks)."""
    amps, stuck = np.asarray(amps), np.asarray(stuck)
    order = np.argsort(amps)
    amps, stuck = amps[order], stuck[order]
    bad = np.flatnonzero(stuck >= STICK_LIMIT)
    if bad.size == 0:
        return float(amps[0])
    if bad[-1] == amps.size - 1:
        return float("nan")
    # between the last sticking amplitude and the next: geometric midpoint
    return float(np.sqrt(amps[bad[-1]] * amps[bad[-1] + 1]))


def _quenched(amps, stuck) -> np.ndarray:
    """Where the stick-slip is quenched: the wheel sticks for less than
    :data:`STICK_LIMIT` of the window at this amplitude and at every larger one of the
    same frequency (a tiny dither on an axis that happens to slide in the window, or
    a point between two sticking ones, is not a dither that quenches)."""
    amps, stuck = np.asarray(amps, dtype=float), np.asarray(stuck, dtype=float)
    order = np.argsort(amps)
    ok_sorted = np.flip(np.logical_and.accumulate(np.flip(stuck[order] < STICK_LIMIT)))
    ok = np.empty(amps.size, dtype=bool)
    ok[order] = ok_sorted
    return ok


def slow_growth(member, model, law, freq, amps, *, cache: _Cache, dt) -> np.ndarray:
    """Growth of the slow part of the cross-elevation error over the paper's run at each
    amplitude (Hz, rad/s): its largest magnitude over 30-40 s over that over 20-30 s,
    the slow part being the error averaged over one dither period (a full trace each)."""
    from toolkit.friction.dither import Dither
    from toolkit.simulation.simulator import simulate

    out = []
    for a in amps:
        k = "slow|" + _key(member, a, freq, dt)
        if k not in cache.data:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                r = simulate(model.plant, law, PAPER_RUN.duration, dt=dt, inputs={
                    "rate": member.rate, "dither": Dither(float(a), float(freq), "sine")})
            x, t = np.asarray(r["cross_elevation_error"]), np.asarray(r.t)
            n = max(1, int(round(1.0 / (freq * dt))))
            slow = np.convolve(x, np.ones(n) / n, mode="same")
            late = np.abs(slow[(t >= 30.0) & (t < 40.0 - 1.0 / freq)]).max()
            early = np.abs(slow[(t >= 20.0) & (t < 30.0)]).max()
            cache.data[k] = float(late / early)
            cache.save()
        out.append(cache.data[k])
    return np.asarray(out)


def slow_quench(amps, growth) -> float:
    """Smallest amplitude from which on the slow part of the error does not grow (growth
    at most ``1 + SLOW_FLOOR`` there and at every larger amplitude): the geometric
    midpoint between the last amplitude where it grows and the next (NaN when even the
    largest grows, or none does)."""
    amps, growth = np.asarray(amps), np.asarray(growth)
    bad = np.flatnonzero(growth > 1.0 + SLOW_FLOOR)
    if bad.size == 0:
        return float("nan")  # decays everywhere: the sweep does not bracket it
    if bad[-1] == amps.size - 1:
        return float("nan")
    return float(np.sqrt(amps[bad[-1]] * amps[bad[-1] + 1]))


def study_axis(key: str, cache: _Cache, **options) -> dict:
    """Every figure of one axis (see the module docstring); ``options`` go to the
    design (``select_dither``), for example ``lugre_contact=True``."""
    from tests.design.family import build, member
    from toolkit.design.predictor import DitherPredictor
    from toolkit.design.selection import select_dither

    m = member(key)
    model, law = build(key)
    t = time.perf_counter()
    d = select_dither(model, rate=m.rate, law=law, **options)
    t_select = time.perf_counter() - t
    rec = {"axis": key, "name": model.name, "law": m.law, "rate_mdeg_s": m.rate / MDEG,
           "states": model.plant.nstates, "sample_rate_hz": model.sample_rate,
           "needed": d.needed, "undithered": d.undithered, "feasible": d.feasible,
           "select_s": t_select}
    if not d.feasible:
        rec["reason"] = d.reason
        return rec
    p = DitherPredictor(model, rate=m.rate, settings=d.settings)
    f_lo, f_hi = 0.8 * p.f_struct, model.sample_rate / d.settings.samples_per_period
    d_break = p.breakaway_amplitudes()
    pq = d.quench_amplitude if d.quench_amplitude is not None else float("nan")
    fine = d.amplitude * np.geomspace(1 / 8, 4.0, FINE)
    if np.isfinite(pq):  # resolve the quench: 10 % steps around the predicted one
        fine = np.concatenate([fine, pq * np.geomspace(0.7, 1.4, QUENCH)])
    fine = np.unique(np.append(fine, d.amplitude))
    freqs = np.geomspace(f_lo, f_hi, GRID)
    cap = d.settings.max_amplitude
    centre = {}
    grid_pts = []
    for f in freqs:
        db = float(np.interp(f, p.frequencies, d_break))
        hi = 6.0 * db if cap is None else min(6.0 * db, cap)
        amps = np.geomspace(min(0.5 * db, hi / 4), hi, GRID)
        centre[float(f)] = float(np.sqrt(amps[0] * amps[-1]))
        grid_pts += [(float(a), float(f)) for a in amps]
    dt_of = _step_of(model, law, m.rate, lambda f: d.amplitude if f == d.frequency
                     else centre.get(f, d.amplitude))
    pts = [(0.0, 0.0)] + [(float(a), float(d.frequency)) for a in fine] + grid_pts
    res = simulate_points(m, model, law, pts, cache=cache, dt_of=dt_of)
    und = res[0]
    sim_fine = np.array([r[0] for r in res[1:1 + fine.size]])
    stuck_fine = np.array([r[2] for r in res[1:1 + fine.size]])
    sim_grid = np.array([r[0] for r in res[1 + fine.size:]])
    stuck_grid = np.array([r[2] for r in res[1 + fine.size:]])
    i_c = int(np.argmin(np.abs(fine - d.amplitude)))
    chosen = float(sim_fine[i_c])
    # only dithers that quench the stick-slip count: a point whose wheel still sticks
    # has a window maximum that depends on where the slow cycle is at 35 s
    q_fine = np.where(_quenched(fine, stuck_fine), sim_fine, np.inf)
    j = int(np.argmin(q_fine)) if np.isfinite(q_fine).any() else i_c
    all_pts = pts[1:]
    q_grid = np.concatenate([np.where(_quenched(np.arange(GRID), row), err, np.inf)
                             for row, err in zip(stuck_grid.reshape(GRID, GRID),
                                                 sim_grid.reshape(GRID, GRID), strict=True)])
    all_err = np.concatenate([q_fine, q_grid])
    g = int(np.argmin(all_err)) if np.isfinite(all_err).any() else i_c
    sq = simulated_quench(fine, stuck_fine)
    slow = {}
    if m.law == "lugre" and np.isfinite(pq):
        # a LuGre contact hardly sticks: its quench is where the slow cycle decays
        amps_q = pq * np.geomspace(0.5, 2.0, SLOW)
        growth = slow_growth(m, model, law, d.frequency, amps_q, cache=cache,
                             dt=dt_of(d.frequency))
        if np.all(growth <= 1.0 + SLOW_FLOOR):  # no growth over the sweep: extend it down
            low = pq * np.geomspace(1 / 16, 0.5, SLOW)[:-1]
            growth = np.concatenate([slow_growth(m, model, law, d.frequency, low,
                                                 cache=cache, dt=dt_of(d.frequency)), growth])
            amps_q = np.concatenate([low, amps_q])
        sq = slow_quench(amps_q, growth)
        slow = {"slow_amplitudes_deg_s": (amps_q / DEG).tolist(),
                "slow_growth": growth.tolist()}
    pc = DitherPredictor(model, rate=m.rate, settings=d.settings).evaluate(
        fine, [d.frequency], exact_decay=True)
    rec.update({
        "chosen_amplitude_deg_s": d.amplitude / DEG, "chosen_frequency_hz": d.frequency,
        "binding": list(d.binding), "predicted_mdeg": d.predicted_cross_elevation_error / MDEG,
        "simulated_mdeg": chosen, "undithered_mdeg": und[0] / MDEG,
        "chosen_stuck": float(stuck_fine[i_c]),
        "fine_min_mdeg": float(sim_fine[j]) / MDEG,
        "fine_best_amplitude_deg_s": float(fine[j]) / DEG,
        "ratio_fine": chosen / float(sim_fine[j]),
        "grid_min_mdeg": float(all_err[g]) / MDEG,
        "grid_best_stuck": float(np.concatenate([stuck_fine, stuck_grid])[g]),
        "grid_best_deg_s_hz": [all_pts[g][0] / DEG, all_pts[g][1]],
        "ratio_grid": chosen / float(all_err[g]),
        "predicted_quench_deg_s": pq / DEG, "simulated_quench_deg_s": sq / DEG,
        "quench_ratio": pq / sq if np.isfinite(sq) else None,
        "fine_amplitudes_deg_s": (fine / DEG).tolist(),
        "fine_simulated_mdeg": (sim_fine / MDEG).tolist(),
        "fine_stuck": stuck_fine.tolist(),
        "fine_predicted_mdeg": (np.asarray(pc.cross_elevation_error[0]) / MDEG).tolist(),
        "grid_frequencies_hz": freqs.tolist(),
        "grid_simulated_mdeg": (sim_grid / MDEG).reshape(GRID, GRID).tolist(),
        "grid_stuck": stuck_grid.reshape(GRID, GRID).tolist(),
        "grid_amplitudes_deg_s": [[a / DEG for a, f in grid_pts[i * GRID:(i + 1) * GRID]]
                                  for i in range(GRID)],
        **slow,
    })
    rec["simulated_mdeg"] = chosen / MDEG
    return rec


def axes() -> list[str]:
    from tests.design.family import FAMILY, REFERENCE

    return list(REFERENCE) + [m.key for m in FAMILY]


#: the per-axis figures of the recorded table (the curves are recorded apart)
TABLE = ("axis", "law", "rate_mdeg_s", "needed", "chosen_amplitude_deg_s",
         "chosen_frequency_hz", "binding", "predicted_mdeg", "simulated_mdeg",
         "undithered_mdeg", "fine_min_mdeg", "ratio_fine", "grid_min_mdeg",
         "grid_best_deg_s_hz", "ratio_grid", "predicted_quench_deg_s",
         "simulated_quench_deg_s", "quench_ratio")


def _row(r) -> dict:
    return {k: (", ".join(r[k]) if k == "binding" else
                ", ".join(f"{x:.4g}" for x in r[k]) if k == "grid_best_deg_s_hz"
                else r.get(k)) for k in TABLE}


def run() -> dict:
    from tests.design.family import FAMILY, LUGRE_CHECKS

    cache = _Cache(os.environ.get("DITHER_STUDY_CACHE"))
    recs = [study_axis(k, cache) for k in axes()]
    ok = [r for r in recs if r.get("feasible")]
    karnopp = [r for r in ok if r["law"] != "lugre" and r.get("quench_ratio") is not None]
    qe = [abs(r["quench_ratio"] - 1.0) for r in karnopp]
    lugre = [m.key for m in FAMILY if m.law == "lugre"]
    # the axes with a LuGre contact studied apart, and every LuGre axis again with the
    # presliding prediction off (DesignSettings(lugre_presliding=False))
    checks = [study_axis(k, cache) for k in LUGRE_CHECKS]
    off = [study_axis(k, cache, lugre_presliding=False) for k in lugre + list(LUGRE_CHECKS)]
    return {
        "axes": [_row(r) for r in ok],
        "lugre_checks": [_row(r) for r in checks if r.get("feasible")],
        "lugre_presliding_off": [_row(r) for r in off if r.get("feasible")],
        "lugre_presliding_off_infeasible": [r["axis"] for r in off if not r.get("feasible")],
        "worst_ratio_fine": max(r["ratio_fine"] for r in ok),
        "worst_ratio_grid": max(r["ratio_grid"] for r in ok),
        "worst_ratio_lugre_checks": max((max(r["ratio_fine"], r["ratio_grid"])
                                         for r in checks if r.get("feasible")), default=None),
        "worst_quench_error": max(qe) if qe else None,
        "worst_quench_error_lugre": max(
            (abs(r["quench_ratio"] - 1.0) for r in ok
             if r["law"] == "lugre" and r.get("quench_ratio") is not None), default=None),
        "axes_within_target": sum(r["ratio_fine"] <= TARGET and r["ratio_grid"] <= TARGET
                                  for r in ok),
        "axes_studied": len(ok),
        "infeasible": [r["axis"] for r in recs if not r.get("feasible")],
        "curves": {r["axis"]: {k: r[k] for k in r if k.startswith(("fine_", "grid_", "slow_"))}
                   for r in ok},
    }


if __name__ == "__main__":
    import sys

    cache = _Cache(os.environ.get("DITHER_STUDY_CACHE"))
    args = sys.argv[1:]
    opts = {k.replace("-", "_"): True for k in ("lugre-contact",) if f"--{k}" in args}
    if "--no-lugre-presliding" in args:  # the Karnopp prediction for a LuGre law
        opts["lugre_presliding"] = False
    for k in ([a for a in args if not a.startswith("--")] or axes()):
        r = study_axis(k, cache, **opts)
        print(json.dumps({x: r[x] for x in r if not x.startswith(("fine_", "grid_", "slow_"))
                          or x in ("fine_min_mdeg", "grid_min_mdeg", "grid_best_deg_s_hz")},
                         default=str))
