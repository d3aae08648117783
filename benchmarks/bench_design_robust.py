"""The robust design (a friction known only within a range) against the reference
simulator, on the built-in model, its stiff-drive variant and the family of axes that are
not the GBT model (tests/design/family.py), and its cost.

Per axis, at its tracking rate and with its friction law, with the paper's ranges
``mu`` 0.0012-0.002 and ``a`` 1.2-1.3 (:data:`RANGES`, eq. 2-3 of the paper, for hard
steel):

- the robust design (``select_dither(..., friction_range=RANGES)``): chosen amplitude and
  frequency, the predicted worst case, the corner that sets it and the least quench
  margin over the corners; its cost (``select_s``, warm, one call) beside the nominal
  design's (``nominal_select_s``);
- a simulated worst-case sweep at the chosen frequency: ``AMPLITUDES`` amplitudes from a
  quarter to four times the chosen one, the chosen one among them, each simulated at the
  four corners of the range (the Karnopp law of the model at the corner; a Stribeck or
  LuGre law with its Tc and Ts set to the corner's, :func:`toolkit.design.robust.law_at`)
  under the paper's protocol (:data:`toolkit.simulation.protocol.PAPER_RUN`, 40 s from
  rest, maximum absolute cross-elevation error over 35-40 s), at the step that resolves
  the chosen dither; the worst case of an amplitude is the largest error over the corners;
- ``ratio``: the chosen dither's simulated worst case over the best simulated worst case
  of the sweep, counting only the amplitudes that quench the stick-slip at every corner
  (the wheel sticks for less than ``STICK_LIMIT`` of the window there and at every
  larger amplitude, as in benchmarks/bench_design_family.py: a sticking point's window
  maximum depends on where the slow cycle is at 35 s); ``chosen_quenched`` says whether
  the chosen dither itself quenches at every corner (``chosen_stuck_max``: its largest
  stuck fraction over them), a ratio below 1 that it does not;
- the nominal design (at the nominal friction alone) simulated at the same corners:
  ``nominal_worst_mdeg``, ``nominal_stuck_corners`` (corners where the wheel still
  sticks for ``STICK_LIMIT`` or more of the window) and ``nominal_ratio`` against the same
  best worst case.

Simulated points are cached in a JSON file when ``DITHER_ROBUST_CACHE`` names one (keyed
by axis, law, rate, corner, dither and step); the figures are the same either way.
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

RANGES = {"mu": (0.0012, 0.002), "a": (1.2, 1.3)}  #: the paper's ranges, eq. 2-3
AMPLITUDES = 11  #: amplitudes of the worst-case sweep at the chosen frequency
STICK_LIMIT = 0.05  #: stuck fraction of the window below which the stick-slip is quenched
TARGET = 1.5  #: the chosen worst case within 1.5 x of the best simulated worst case

TARGETS = {"axes_within_target_family": (">=", 8)}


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


def corners():
    """The corners of :data:`RANGES`, as ``{"mu": ..., "a": ...}``."""
    (m0, m1), (a0, a1) = RANGES["mu"], RANGES["a"]
    return [{"mu": m, "a": a} for m in (m0, m1) for a in (a0, a1)]


def _simulate(member, model, law, points, dt, cache: _Cache) -> list:
    """``[(max |xel| rad, stuck fraction)]`` of each ``(corner, amplitude, frequency)``."""
    from toolkit.design.robust import law_at
    from toolkit.friction.dither import Dither
    from toolkit.simulation.simulator import simulate_batch

    h = hashlib.sha256(f"{member.toml}|{member.law}|{member.rate!r}".encode()).hexdigest()
    out, todo = [None] * len(points), []
    for i, (c, a, f) in enumerate(points):
        k = f"{member.key}|{h[:12]}|{c['mu']:.6g},{c['a']:.6g}|{a:.9e}|{f:.9e}|{dt:.9e}"
        if k in cache.data:
            out[i] = cache.data[k]
        else:
            todo.append((i, c, a, f, k))
    if todo:
        base = model.friction if law is None else law
        cases = [{"friction": law_at(model, base, c),
                  "inputs": {"rate": member.rate, "dither": Dither(float(a), float(f), "sine")}}
                 for _, c, a, f, _ in todo]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            s = simulate_batch(model.plant, cases, PAPER_RUN.duration, dt=dt, workers=1,
                               summary=PAPER_RUN.window)
        xel, st = s.max_abs("cross_elevation_error"), np.asarray(s.stuck_fraction)
        for j, (i, _, _, _, k) in enumerate(todo):
            out[i] = cache.data[k] = [float(xel[j]), float(st[j])]
        cache.save()
    return out


def _step(model, law, rate, amplitude, frequency) -> float:
    from toolkit.friction.dither import Dither
    from toolkit.simulation import steps as _steps

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return _steps.step_for(model.plant, model.friction if law is None else law, dt=None,
                               inputs={"rate": rate, "dither": Dither(
                                   float(amplitude), float(frequency), "sine")})


def _quenched(amps, stuck) -> np.ndarray:
    """Where an amplitude quenches at one corner: stuck below :data:`STICK_LIMIT` there
    and at every larger amplitude."""
    order = np.argsort(amps)
    ok_sorted = np.flip(np.logical_and.accumulate(np.flip(stuck[order] < STICK_LIMIT)))
    ok = np.empty(amps.size, dtype=bool)
    ok[order] = ok_sorted
    return ok


def _sweep(m, model, law, amps, cs, frequency, dt, cache, i_c, decisive) -> np.ndarray:
    """``(max |xel| rad, stuck fraction)`` of each amplitude at each corner, shape
    ``(amplitudes, corners, 2)``. With ``decisive``, only the amplitudes that can set the
    best worst case: from the largest down to the first that sticks at some corner (it
    and every smaller amplitude then cannot count, :func:`_quenched`), and the chosen one
    (index ``i_c``) in any case; the others are NaN."""
    if not decisive:
        pts = [(c, float(a), float(frequency)) for a in amps for c in cs]
        return np.array(_simulate(m, model, law, pts, dt, cache)).reshape(amps.size, len(cs), 2)
    res = np.full((amps.size, len(cs), 2), np.nan)

    def at(k):
        res[k] = _simulate(m, model, law, [(c, float(amps[k]), float(frequency)) for c in cs],
                           dt, cache)

    for k in np.argsort(amps)[::-1]:
        at(k)
        if np.any(res[k, :, 1] >= STICK_LIMIT):
            break
    if np.isnan(res[i_c]).any():
        at(i_c)
    return res


def study_axis(key: str, cache: _Cache, *, amplitudes: int = AMPLITUDES,
               decisive: bool = False, **options) -> dict:
    """Every figure of one axis (see the module docstring); ``options`` go to both
    designs (``select_dither``), for example ``lugre_contact=True``.

    ``decisive=True`` (the slow test's check) simulates only the sweep's amplitudes that
    can set its best worst case (:func:`_sweep`) and times the designs without a first
    warm-up call: every figure is the same but the timings and the sweep's curve
    (``sweep_worst_mdeg`` NaN at the amplitudes left out)."""
    from tests.design.family import build, member
    from toolkit.design.selection import select_dither

    m = member(key)
    model, law = build(key)
    if not decisive:
        select_dither(model, rate=m.rate, law=law, check_need=False, friction_range=RANGES,
                      **options)
    t = time.perf_counter()
    d = select_dither(model, rate=m.rate, law=law, check_need=False, friction_range=RANGES,
                      **options)
    t_robust = time.perf_counter() - t
    t = time.perf_counter()
    nom = select_dither(model, rate=m.rate, law=law, check_need=False, **options)
    t_nominal = time.perf_counter() - t
    rec = {"axis": key, "law": m.law, "rate_mdeg_s": m.rate / MDEG, "feasible": d.feasible,
           "select_s": t_robust, "nominal_select_s": t_nominal}
    if not d.feasible:
        rec["reason"] = d.reason
        return rec
    r = d.robust
    amps = np.unique(np.append(d.amplitude * np.geomspace(0.25, 4.0, amplitudes),
                               d.amplitude))
    cs = corners()
    dt = _step(model, law, m.rate, d.amplitude, d.frequency)
    i_c = int(np.argmin(np.abs(amps - d.amplitude)))
    res = _sweep(m, model, law, amps, cs, d.frequency, dt, cache, i_c, decisive)
    err, stuck = res[..., 0], res[..., 1]
    worst = err.max(axis=1)
    ok = np.logical_and.reduce([_quenched(amps, stuck[:, j]) for j in range(len(cs))])
    best = float(np.min(np.where(ok, worst, np.inf)))
    j_best = int(np.argmin(np.where(ok, worst, np.inf))) if np.isfinite(best) else i_c
    dt_n = _step(model, law, m.rate, nom.amplitude, nom.frequency)
    res_n = np.array(_simulate(m, model, law, [(c, float(nom.amplitude),
                                                 float(nom.frequency)) for c in cs],
                               dt_n, cache))
    rec.update({
        "chosen_amplitude_deg_s": d.amplitude / DEG, "chosen_frequency_hz": d.frequency,
        "predicted_worst_mdeg": r.worst.predicted_cross_elevation_error / MDEG,
        "predicted_worst_corner": r.worst.label,
        "least_quench_margin": min(c.quench_margin for c in r.cases
                                   if c.quench_margin is not None),
        "quench_monotone": r.quench_monotone, "interior_added": list(r.added),
        "simulated_worst_mdeg": float(worst[i_c]) / MDEG,
        "simulated_worst_corner": "mu={mu:.4g}, a={a:.4g}".format(
            **cs[int(np.argmax(err[i_c]))]),
        "chosen_stuck_max": float(stuck[i_c].max()),
        "chosen_quenched": bool(ok[i_c]),
        "best_worst_mdeg": best / MDEG if np.isfinite(best) else None,
        "best_worst_amplitude_deg_s": float(amps[j_best]) / DEG,
        "ratio": float(worst[i_c]) / best if np.isfinite(best) else None,
        "nominal_amplitude_deg_s": nom.amplitude / DEG,
        "nominal_frequency_hz": nom.frequency,
        "nominal_worst_mdeg": float(res_n[:, 0].max()) / MDEG,
        "nominal_stuck_corners": int(np.sum(res_n[:, 1] >= STICK_LIMIT)),
        "nominal_ratio": (float(res_n[:, 0].max()) / best if np.isfinite(best) and
                          nom.frequency == d.frequency else None),
        "sweep_amplitudes_deg_s": (amps / DEG).tolist(),
        "sweep_worst_mdeg": (worst / MDEG).tolist(),
        "sweep_quenched": ok.tolist(),
    })
    return rec


def axes() -> list[str]:
    from tests.design.family import FAMILY, REFERENCE

    return list(REFERENCE) + [m.key for m in FAMILY]


#: the per-axis figures of the recorded table
TABLE = ("axis", "law", "rate_mdeg_s", "chosen_amplitude_deg_s", "chosen_frequency_hz",
         "predicted_worst_mdeg", "predicted_worst_corner", "least_quench_margin",
         "simulated_worst_mdeg", "simulated_worst_corner", "chosen_stuck_max",
         "chosen_quenched", "best_worst_mdeg", "ratio",
         "nominal_amplitude_deg_s", "nominal_worst_mdeg", "nominal_stuck_corners",
         "select_s", "nominal_select_s")


def summarise(recs) -> dict:
    """The recorded figures of the axes ``recs``."""
    from tests.design.family import REFERENCE

    ok = [r for r in recs if r.get("feasible")]
    fam = [r for r in ok if r["axis"] not in REFERENCE]
    return {
        "axes": [{k: r.get(k) for k in TABLE} for r in ok],
        "worst_ratio": max((r["ratio"] for r in ok if r.get("ratio") is not None),
                           default=None),
        "axes_within_target": sum(r.get("ratio") is not None and r["ratio"] <= TARGET
                                  for r in ok),
        "axes_within_target_family": sum(r.get("ratio") is not None and r["ratio"] <= TARGET
                                         for r in fam),
        "axes_studied": len(ok),
        "infeasible": [r["axis"] for r in recs if not r.get("feasible")],
        "select_s_max": max(r["select_s"] for r in recs),
        "nominal_select_s_max": max(r["nominal_select_s"] for r in recs),
        "curves": {r["axis"]: {k: r[k] for k in r if k.startswith("sweep_")} for r in ok},
    }


def run() -> dict:
    from tests.design.family import FAMILY

    cache = _Cache(os.environ.get("DITHER_ROBUST_CACHE"))
    out = summarise([study_axis(k, cache) for k in axes()])
    # the LuGre axes again with the presliding prediction off (lugre_presliding=False)
    off = [study_axis(m.key, cache, lugre_presliding=False) for m in FAMILY
           if m.law == "lugre"]
    out["lugre_presliding_off"] = [{k: r.get(k) for k in TABLE} for r in off
                                   if r.get("feasible")]
    return out


if __name__ == "__main__":
    import sys

    cache = _Cache(os.environ.get("DITHER_ROBUST_CACHE"))
    args = sys.argv[1:]
    opts = {k.replace("-", "_"): True for k in ("lugre-contact",) if f"--{k}" in args}
    if "--no-lugre-presliding" in args:  # the Karnopp prediction for a LuGre law
        opts["lugre_presliding"] = False
    for k in ([a for a in args if not a.startswith("--")] or axes()):
        r = study_axis(k, cache, **opts)
        print(json.dumps({x: r[x] for x in r if not x.startswith("sweep_")}, default=str),
              flush=True)
