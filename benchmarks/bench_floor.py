"""The simulator's compiled loop against the minimal loop of the same motion, on the
built-in 16-state model at the dithered default step, all measured in the same run.

The case: :func:`toolkit.models.telescope.gbt` tracking 0.3 mdeg/s with the paper's
dither, 0.283 deg/s at 30.7 Hz, for 40 s at the step that resolves it
(:func:`toolkit.simulation.steps.resolving_step`, 0.1016 ms: 393 718 steps).

- ``kernel_cpu_ms``: :func:`toolkit.simulation.kernel_events.run_events`, the loop a
  default ``track`` runs (events located inside the steps, every step's outputs,
  velocity, friction, applied torque, stuck flag and inputs stored), with the
  arguments the simulator gives it (captured from a ``track`` call);
  ``boundary_cpu_ms``: :func:`toolkit.simulation.kernel.run_case`, the same with the
  events at the step boundaries.
- ``floor_cpu_ms``: the minimal loop written here: the state and the velocity only
  (``x <- Ad x + Bde u + Bdf T``, ``v`` from the velocity row), the Karnopp law at the
  step boundaries, the constant rate and the sine dither written into the loop, only
  the velocity stored, compiled with ``fastmath`` (numba, not cached).
- ``kernel_vs_floor``: the median over fifteen interleaved rounds of the ratio of the
  CPU times within each round (the rounds' extremes beside it); ``boundary_vs_floor``
  the same for the boundary loop. Target: ``kernel_vs_floor <= 1.3`` (recorded as
  missed where it is). ``kernel_vs_floor_of_minima``: the ratio of the two loops'
  fastest rounds, the estimate least moved by other work on a shared machine (its
  interruptions only ever add time).
- ``track_ms``: the whole ``track`` call (step check, discretisation from the cache,
  input program, the loop, the result), wall time, median of five.
- ``floor_velocity_rel_diff``: the largest difference between the floor's velocity and
  the boundary loop's, relative to the largest velocity (the two compute the same
  motion in another order of the sums: a check that the floor is the same problem).
"""

from __future__ import annotations

import math
import os
import statistics
import time

import numpy as np

TARGETS = {"kernel_vs_floor": ("<=", 1.3)}

ROUNDS = 15
DURATION = 40.0


def _floor_loop():
    """The minimal loop, compiled on first use."""
    from numba import njit

    @njit(fastmath=True, nogil=True)
    def floor(Ad, Bde, bdf, cv, dv, u_const, j_sine, amp, omega, dt, N, x0, law, V):
        n = Ad.shape[0]
        m = Bde.shape[1]
        Tc, Ts, vc, Tb, g = law[0], law[1], law[2], law[3], law[4]
        x = x0.copy()
        xn = np.empty(n)
        ua = u_const.copy()
        ub = u_const.copy()
        ua[j_sine] = 0.0
        v = law[5]
        for i in range(N):
            ub[j_sine] = amp * math.sin(omega * ((i + 1) * dt))
            v0 = 0.0
            for j in range(m):
                v0 += dv[j] * ub[j]
            for k in range(n):
                s = 0.0
                for j in range(m):
                    s += Bde[k, j] * ua[j]
                for j in range(n):
                    s += Ad[k, j] * x[j]
                xn[k] = s
                v0 += cv[k] * s
            Td = v0 / g
            if abs(v) > vc and (v0 - g * Tc * (1.0 if v > 0.0 else -1.0)) * v > 0.0:
                T = -Tc if v > 0.0 else Tc
            elif abs(Td) <= Ts:
                T = -Td
            else:
                T = -Tb if Td > 0.0 else Tb
            for k in range(n):
                x[k] = xn[k] + bdf[k] * T
            V[i] = v
            v = v0 + g * T
            ua[j_sine] = ub[j_sine]
        return x

    return floor


def _captured_args(model, rate, dither):
    """The arguments of the loop a ``track`` call runs (run_events)."""
    from toolkit.simulation import kernel_events as ev

    real = ev.run_events
    seen = []

    def capture(*args):
        seen.append(args)
        return real(*args)

    ev.run_events = capture
    try:
        model.track(rate, dither=dither, duration=DURATION)
    finally:
        ev.run_events = real
    return seen[0]


def run() -> dict:
    from toolkit.core.units import DEG, MDEG
    from toolkit.friction.dither import Dither
    from toolkit.models.telescope import gbt
    from toolkit.simulation import kernel as kk
    from toolkit.simulation import kernel_events as ev
    from toolkit.simulation.simulator import discretize

    figures: dict = {"load_average_1min_at_start": round(os.getloadavg()[0], 2)}
    model = gbt()
    rate, dither = 0.3 * MDEG, Dither(0.283 * DEG, 30.7)
    args = _captured_args(model, rate, dither)
    dt, N, x0, law = args[10], args[11], args[12], args[13]
    kinds, par = args[6], args[7]
    dp = discretize(model.plant, dt)
    j_sine = int(np.flatnonzero(kinds == kk.IN_SINE)[0])
    const = np.where(kinds == kk.IN_CONSTANT, par[:, 0], 0.0)
    assert np.all((kinds == kk.IN_SINE) | (kinds == kk.IN_CONSTANT))
    floor = _floor_loop()
    Ad, Bde = np.ascontiguousarray(dp.Ad), np.ascontiguousarray(dp.Bde)
    cv = np.ascontiguousarray(dp.C[dp.i_velocity])
    dv = np.ascontiguousarray(dp.De[dp.i_velocity])
    V = np.empty(N)

    loops = {"kernel": lambda: ev.run_events(*args),
             "boundary": lambda: kk.run_case(*args[:28]),
             "floor": lambda: floor(Ad, Bde, dp.Bdf, cv, dv, const, j_sine, par[j_sine, 0],
                                    par[j_sine, 1], dt, N, x0, law, V)}
    for fn in loops.values():
        fn()
    # the floor solves the same problem: its velocity against the boundary loop's
    vel = args[16]
    figures["floor_velocity_rel_diff"] = float(np.abs(V - vel).max() / np.abs(vel).max())
    cpu = {k: [] for k in loops}
    for _ in range(ROUNDS):  # interleaved, so that load on the machine hits all alike
        for name, fn in loops.items():
            c0 = time.process_time()
            fn()
            cpu[name].append(time.process_time() - c0)
    for name in loops:
        figures[f"{name}_cpu_ms"] = round(statistics.median(cpu[name]) * 1e3, 3)
    for name in ("kernel", "boundary"):
        r = [a / b for a, b in zip(cpu[name], cpu["floor"], strict=True)]
        figures[f"{name}_vs_floor"] = round(statistics.median(r), 3)
        figures[f"{name}_vs_floor_rounds_min"] = round(min(r), 3)
        figures[f"{name}_vs_floor_rounds_max"] = round(max(r), 3)
        figures[f"{name}_vs_floor_of_minima"] = round(min(cpu[name]) / min(cpu["floor"]), 3)
    figures["steps"] = int(N)
    figures["dt_ms"] = round(dt * 1e3, 6)
    figures["states"] = int(dp.nstates)
    walls = []
    for _ in range(5):
        t0 = time.perf_counter()
        model.track(rate, dither=dither, duration=DURATION)
        walls.append(time.perf_counter() - t0)
    figures["track_ms"] = round(statistics.median(walls) * 1e3, 3)
    figures["load_average_1min_at_end"] = round(os.getloadavg()[0], 2)
    for k, v in figures.items():
        print(f"  {k}: {v}")
    return figures
