"""Harmonic balance of a friction loop: the describing-function prediction of its cycle.

The fundamental of ``Tc sgn(B + a sin theta)`` (bias ``B``: the mean velocity, fixed by
the DC balance of the loop with the mean friction) balances the loop when
``1 + N_A(a, B) H(j w) = 0``, with ``H`` the transfer function from friction to
velocity; each solution's stability is the Loeb criterion. Stiction is not
representable in the describing function of a static law: the Coulomb level is used
and the result says so. :func:`df_start` puts an autonomous loop on the balance's cycle,
the start of the exact method's search.

References
----------
.. [1] A. Gelb and W. E. Vander Velde, "Multiple-Input Describing Functions and
   Nonlinear System Design", McGraw-Hill 1968.
"""

from __future__ import annotations

import math

import numpy as np

from toolkit.analysis.describing import (
    bias_df,
    coulomb_bias_df,
    dc_balance_problem,
    dc_bias,
    loeb,
    loop_response,
)
from toolkit.analysis.loops import ZERO_TOL, sliding
from toolkit.analysis.results import LimitCycle
from toolkit.core.roots import brentq
from toolkit.core.signature import keywords
from toolkit.linear.eigen import eigenvalues
from toolkit.linear.freqresp import (
    HessenbergForm,
    ModalForm,
    frequency_response,
    use_hessenberg,
)

__all__ = ["predict_df", "df_start"]

@keywords
def predict_df(loop, *, Tc, Ts, omega=None, sampled=None) -> LimitCycle:
    """The describing function's limit cycle of a split loop (``method="df"``).

    Parameters
    ----------
    loop : Loop
        The split loop (:func:`toolkit.analysis.loops.loop_from_plant`), its constant
        inputs included.
    Tc : float or StribeckLevel
        Coulomb level, N m (a Stribeck law's level gives its own describing function).
    Ts : float
        Stiction level, N m: not representable, named in the result's note.
    omega : ndarray, optional
        Frequency grid (rad/s, sorted) scanned for the phase crossovers; default 4000
        points from 1e-3 times the slowest to 1e3 times the fastest mode (at most
        0.999 times the Nyquist frequency of a sampled loop).
    sampled : SampledLoop, optional
        The axis's sampled loop (:func:`toolkit.analysis.describing.sampled_loop`): the
        balance, the Loeb test and the outputs' fundamentals are then those of the loop
        on ``z = exp(j w Ts)`` with the hold and the delay; the DC balance is the
        continuous loop's (the same at ``z = 1``). None (default): the continuous loop.

    Returns
    -------
    LimitCycle
        With ``method="df"``; ``intersections`` holds every harmonic-balance solution.

    See Also
    --------
    toolkit.analysis.limitcycle.predict_limit_cycle : the public entry point.
    df_start : the state at the start of the balance's cycle.
    """
    # DC balance of the mean velocity: B = v_e0 + h0 * mean(T), mean(T) = -N_B B
    v_sl, sl_stable = sliding(loop, Tc=Tc)
    base = dict(method="df", sliding_velocity=v_sl, sliding_stable=sl_stable)
    if loop.autonomous:  # no exogenous input: the odd law's cycle has no bias
        v_e0, h0 = 0.0, 0.0
    else:
        try:
            x_e, _ = loop.steady_ramp(loop.g)
            x_1, _ = loop.steady_ramp(loop.b)
        except np.linalg.LinAlgError:
            return LimitCycle(False, reason=(
                "describing function undecided: the exogenous inputs drive an integrator "
                "that the velocity sees, so the loop has no DC balance for the bias"),
                **base)
        v_e0 = loop.velocity(x_e)
        h0 = float(loop.c @ x_1)

    def bias(Aa):
        return dc_bias(Aa, Tc=Tc, v_e0=v_e0, h0=h0)

    problem = dc_balance_problem(1.0, Tc=Tc, v_e0=v_e0, h0=h0)
    if problem:
        return LimitCycle(False, reason=f"describing function undecided: {problem}", **base)

    # phase crossovers: Im H(jw) = 0 with Re H(jw) < 0
    w, wlo, whi, Hjw, form = _scan(loop, sampled, omega)
    cands = _crossovers(Hjw, w, _scan_imag(loop, w, Hjw, large=form is not None))
    const_bias = abs(h0) < 1e-14 or v_e0 == 0.0
    B0 = bias(1.0)

    def NA_of(amps):
        amps = np.asarray(amps, dtype=float)
        if const_bias:
            return np.asarray(bias_df(amps, np.full(amps.shape, B0), Tc=Tc)[0], dtype=float)
        return np.array([coulomb_bias_df(a, bias(a), Tc=Tc)[0] for a in amps.ravel()])

    inter = []
    for wc, Nreq in cands:
        a_lo = abs(B0)
        grid = (a_lo * np.geomspace(1.0 + 1e-9, 1e9, 600) if a_lo > 0 else
                np.geomspace(1e-9, 1e9, 600) * (4 * Tc / (math.pi * Nreq)))
        vals = NA_of(grid) - Nreq
        for i in np.flatnonzero(np.sign(vals[:-1]) * np.sign(vals[1:]) < 0):
            a = brentq(lambda aa, Nreq=Nreq: coulomb_bias_df(aa, bias(aa), Tc=Tc)[0] - Nreq,
                       grid[i], grid[i + 1], xtol=1e-15 * grid[i], rtol=1e-14)
            B = bias(a)
            st = (loeb(loop, amplitude=a, omega=wc, Tc=Tc, bias=bias) if sampled is None
                  else sampled.loeb(amplitude=a, omega=wc, Tc=Tc, bias=bias))
            inter.append(dict(amplitude=a, frequency=wc / (2 * math.pi), omega=wc, bias=B,
                              stable=st))
            if sampled is not None:  # where the sampled loop's curve crosses the axis
                inter[-1]["response"] = complex(Hjw(wc)[0])
    # python-control's describing-function response draws the curves in .plot() (built
    # there, as its polyline intersection search costs more than the analysis above)
    amps = (np.geomspace(abs(B0) * 1.0001, abs(B0) * 1e4, 60) if B0 != 0 else
            np.geomspace(1e-6, 1e6, 60) * 4 * Tc / math.pi)
    w_plot = np.geomspace(wlo, whi, 400) if omega is None else w
    resp = dict(A=loop.A, b=loop.b, c=loop.c, Tc=Tc, v_e0=v_e0, h0=h0, biased=B0 != 0,
                amps=amps, omega=w_plot)  # plain data: the result pickles
    if sampled is not None:  # the sampled loop's curve, which no (A, b, c) gives
        w_curve = np.geomspace(w_plot.min(), w_plot.max(), max(w_plot.size, 4000))
        resp.update(omega_sampled=w_curve, H_sampled=Hjw(w_curve))
    stable_ones = [d for d in inter if d["stable"]]
    note = _stiction_note(Tc, Ts)
    if not stable_ones:
        why = ("no intersection of the Nyquist curve with -1/N" if not inter
               else "no stable intersection (Loeb criterion)")
        return LimitCycle(False, reason=f"no limit cycle: {why}; {note}", stable=False if inter
                          else None, intersections=inter, _df=resp, notes=(note,), **base)
    best = max(stable_ones, key=lambda d: d["amplitude"])
    a, wc = best["amplitude"], best["omega"]
    NA = coulomb_bias_df(a, best["bias"], Tc=Tc)[0]
    # fundamental of each output: y1 = G_y(jw) * T1, T1 = -N_A * v1, |v1| = a
    ptp = {}
    if sampled is None:
        Gf = (frequency_response(loop.A, loop.B, loop.C, [wc], form=form)[0]
              + loop.D)[:, loop.i_f]
    else:
        Gf = sampled.outputs(wc, loop.output_names)
    for j, nm in enumerate(loop.output_names):
        ptp[nm] = float(2 * a * NA * abs(Gf[j])) if nm != "velocity" else 2 * a
    notes = (note,) if Ts != Tc else ()
    if sampled is not None:
        notes = (*notes, f"sampled loop: the balance on z = exp(j w Ts) at "
                         f"{1.0 / sampled.sample_period:g} Hz with the hold and the delay")
    return LimitCycle(True, period=2 * math.pi / wc, frequency=wc / (2 * math.pi), omega=wc,
                      amplitude=a,
                      peak_to_peak=ptp, stable=True, reason=note, intersections=inter,
                      _df=resp, notes=notes, **base)


def _scan(loop, sampled, omega):
    """The grid scanned for the phase crossovers (given, or 4000 points from 1e-3 times
    the slowest to 1e3 times the fastest mode, below a sampled loop's Nyquist
    frequency), its ends, the loop's response from friction to velocity and the
    Hessenberg form a large continuous loop's scan and refinements share (None
    otherwise)."""
    lam = eigenvalues(loop.A)
    mag = np.abs(lam[np.abs(lam) > ZERO_TOL * (np.abs(lam).max(initial=0.0) or 1.0)])
    wlo = 1e-3 * (mag.min() if mag.size else 1.0)
    whi = 1e3 * (mag.max() if mag.size else 1.0)
    if sampled is not None:
        whi = min(whi, 0.999 * sampled.nyquist)
        wlo = min(wlo, 1e-3 * whi)
    w = np.geomspace(wlo, whi, 4000) if omega is None else omega
    # one Hessenberg reduction for the scan and every refinement step of a large loop
    form = (HessenbergForm(loop.A) if sampled is None and use_hessenberg(loop.A.shape[0],
                                                                          w.size) else None)

    def Hjw(ww):
        if sampled is not None:
            return sampled.response(np.atleast_1d(ww))
        return loop_response(loop.A, loop.b, loop.c, omega=ww, form=form)

    return w, wlo, whi, Hjw, form


def _crossovers(Hjw, w, im) -> list:
    """(frequency, required N_A) of each phase crossover with ``Re H < 0`` on ``w``
    (``im``: Im H there), located by Brent's method."""
    cands = []
    for i in np.flatnonzero(np.sign(im[:-1]) * np.sign(im[1:]) < 0):
        wc = brentq(lambda ww: Hjw(ww)[0].imag, w[i], w[i + 1], xtol=1e-14 * w[i])
        Hc = Hjw(wc)[0]
        if Hc.real < 0:
            cands.append((wc, -1.0 / Hc.real))  # required N_A
    return cands


def _stiction_note(Tc, Ts) -> str:
    """What the describing function did with the stiction of the law."""
    if hasattr(Tc, "bias_df"):  # a Stribeck law: its curve's describing function
        return ("the stick phase is not representable in a describing function: the "
                "Stribeck curve's describing function used (its stiction level Ts = "
                f"{Ts:.6g} enters as the curve's value at zero speed, the stick does not)")
    return ("stiction is not representable in a describing function: Coulomb level "
            f"Tc used (Ts/Tc = {Ts / Tc:.4g} ignored)")


@keywords
def df_start(loop, *, Tc, Ts):
    """Start of an autonomous loop on the describing function's cycle, or None.

    The state of the harmonic-balance oscillation ``v = a sin(w t)``,
    ``T = -N_A a sin(w t)`` at its upward zero crossing: ``x0 = Im((j w I - A)^{-1}
    B_f (-N_A a))``, on the section ``v = 0`` (``C_v x0 = Im(-H(j w) N_A a) = 0``). The
    intersection chosen is the stable one of largest amplitude, else the largest.

    Parameters
    ----------
    loop : Loop
        The split loop, without exogenous input (autonomous).
    Tc : float
        Coulomb level, N m.
    Ts : float
        Stiction level, N m.

    Returns
    -------
    tuple or None
        ``(x0, amplitude, omega)`` (omega in rad/s), or None when harmonic balance has
        no solution.

    See Also
    --------
    predict_df : the harmonic balance itself.
    """
    df = predict_df(loop, Tc=Tc, Ts=Ts)
    inter = df.intersections
    if not inter:
        return None
    stable = [d for d in inter if d["stable"]]
    best = max(stable or inter, key=lambda d: d["amplitude"])
    a, w = best["amplitude"], best["omega"]
    NA = coulomb_bias_df(a, 0.0, Tc=Tc)[0]
    X = np.linalg.solve(1j * w * np.eye(loop.n) - loop.A, loop.b.astype(complex))
    x0 = np.imag(X * (-NA * a))
    return x0 - loop.c * (loop.velocity(x0) / (loop.c @ loop.c)), a, w


def _scan_imag(loop, w, Hjw, *, large):
    """Im H over the scan ``w``, read only for its sign changes (each refined by solves).

    A large loop's scan takes the modal sum (O(n) per frequency) when its eigenvector
    basis is well conditioned, and the solve ``Hjw`` wherever the sum's sign is not
    beyond its rounding (1e-16 x condition x the terms' moduli, with a margin of 1e3).
    """
    modal = ModalForm(loop.A) if large else None
    if modal is None or not modal.usable:
        return Hjw(w).imag
    Hm, scale = modal.response(w, loop.b, loop.c)
    im = Hm.imag
    unsure = np.flatnonzero(np.abs(im) <= 1e-13 * modal.MAX_CONDITION * scale)
    if unsure.size:
        im[unsure] = Hjw(w[unsure]).imag
    return im
