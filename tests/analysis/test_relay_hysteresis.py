"""Relay with hysteresis: its describing function (python-control's) and its exact
switching orbit against the half-period condition (Hamel; Tsypkin's locus).

Reference, written here independently of the toolkit: the symmetric unimodal orbit of
``x' = A x + B u``, ``u = -F(y)``, with the relay output ``F = +b`` over a half period
``h`` that starts where ``y`` rises through ``+c`` and ends where it falls through
``-c``: ``x(h) = -x(0)`` gives ``x(0) = -(I + e^{A h})^{-1} Gamma(h) (-b B)`` with
``Gamma(h) = int_0^h e^{A s} ds`` (from the exponential of the augmented matrix, which
also covers an integrator), and ``h`` solves ``C x(0) = c``. The amplitude is the
largest ``|y|`` over the half period (bounded scalar maximisation).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import expm
from scipy.optimize import brentq, minimize_scalar

from tests.lazy import ct, deferred
from toolkit.analysis.limitcycle import predict_limit_cycle
from toolkit.errors import ParameterError

# subclasses of python-control's nonlinearity: imported on a test's first call
DeadZoneRelay = deferred("toolkit.friction", "DeadZoneRelay")
RelayHysteresis = deferred("toolkit.friction", "RelayHysteresis")

B_OUT, C_HYST = 1.0, 0.1


def _plant(G):
    s = ct.ss(G)
    return ct.ss(s.A, s.B, s.C, s.D, inputs=["friction"], outputs=["velocity"])


def _fopdt():
    """K e^{-sL} / (1 + s T) with K = 2, T = 1 s, L = 0.3 s (Pade of order 5)."""
    num, den = ct.pade(0.3, 5)
    return _plant(ct.tf([2.0], [1.0, 1.0]) * ct.tf(num, den))


def _third_order():
    """K / (s (s + 1) (s + 2)) with K = 3."""
    return _plant(ct.tf([3.0], [1.0, 3.0, 2.0, 0.0]))


def _half_period_orbit(p, b, c):
    A, Bm, C, D = (np.asarray(M, dtype=float) for M in (p.A, p.B, p.C, p.D))
    n = A.shape[0]
    Bv, Cv, dv = Bm[:, 0], C[0], float(D[0, 0])

    def parts(h):
        M = np.zeros((n + 1, n + 1))
        M[:n, :n], M[:n, n] = A, -b * Bv
        E = expm(M * h)
        x0 = -np.linalg.solve(np.eye(n) + E[:n, :n], E[:n, n])
        return x0, M

    def y_of(x, u):
        return Cv @ x + dv * u

    def cond(h):
        x0, _ = parts(h)
        return y_of(x0, -b) - c

    def y_along(x0, M, t):
        xa = expm(M * t) @ np.append(x0, 1.0)
        return y_of(xa[:n], -b)

    def valid(h):
        # the relay holds +b over (0, h): y starts at +c, stays above -c until h
        x0, M = parts(h)
        ys = np.array([y_along(x0, M, t) for t in np.linspace(0.0, h, 400)[1:-1]])
        return bool(np.all(ys > -c))

    hs = np.linspace(0.05, 20.0, 4000)
    vals = [cond(h) for h in hs]
    roots = [brentq(cond, hs[i], hs[i + 1], xtol=1e-15, rtol=1e-15)
             for i in range(len(hs) - 1) if (vals[i] < 0) != (vals[i + 1] < 0)]
    # the fundamental orbit: the longest valid half period (a Pade approximant has
    # high-frequency symmetric orbits of its own, of a fraction of the delay)
    h = max(r for r in roots if valid(r))
    x0, M = parts(h)

    def minus_abs_y(t):
        return -abs(y_along(x0, M, t))

    ts = np.linspace(0.0, h, 2001)
    j = int(np.argmin([minus_abs_y(t) for t in ts]))
    lo, hi = ts[max(j - 1, 0)], ts[min(j + 1, ts.size - 1)]
    res = minimize_scalar(minus_abs_y, bounds=(lo, hi), method="bounded",
                          options={"xatol": 1e-13 * h})
    return 2 * h, -res.fun


@pytest.mark.parametrize("plant", [_fopdt, _third_order], ids=["fopdt-pade", "third-order"])
def test_relay_hysteresis_orbit_matches_the_half_period_condition(plant):
    p = plant()
    period, amplitude = _half_period_orbit(p, B_OUT, C_HYST)
    lc = predict_limit_cycle(p, RelayHysteresis(B_OUT, C_HYST))
    assert lc.exists and lc.stable and lc.events_per_period == 2
    assert lc.stuck_fraction == 0.0
    # event times to ~1e-13 relative, the orbit's peak by the parabolic refinement of
    # 40000 samples (third-order error, ~1e-12): 1e-8 is the stated requirement
    assert lc.period == pytest.approx(period, rel=1e-8)
    assert 0.5 * lc.peak_to_peak["velocity"] == pytest.approx(amplitude, rel=1e-8)
    # the switching orbit is not the relay's without hysteresis
    plain = predict_limit_cycle(p, RelayHysteresis(B_OUT, 1e-12), samples=None)
    assert abs(plain.period - lc.period) > 1e-3 * lc.period


def test_relay_hysteresis_describing_function_is_python_controls():
    R = RelayHysteresis(1.5, 0.4)
    P = ct.relay_hysteresis_nonlinearity(1.5, 0.4)
    A = np.concatenate([[0.4], np.geomspace(0.4, 400.0, 200)])
    ours = R.describing_function(A)
    theirs = np.array([P.describing_function(a) for a in A])
    np.testing.assert_allclose(ours, theirs, rtol=1e-12, atol=0)
    # the law follows python-control's branches
    for x in [0.0, 0.3, 0.5, 0.3, -0.3, -0.5, -0.3, 0.41, 0.0]:
        assert R(x) == P(x)
    assert not R._isstatic()
    # below c the relay does not switch: its first harmonic is zero; the describing
    # function holds the end of the locus there (see the class's notes)
    assert R.first_harmonic(0.2) == 0.0
    assert R.describing_function(0.2) == R.describing_function(0.4)


def test_relay_hysteresis_describing_function_response_intersections():
    """Amplitudes from below c: python-control's own class gives (nan, nan)
    intersections there; ours gives the one true intersection, at which
    H(j w) N(A) = -1, and its amplitude and frequency are those the exact orbit's
    harmonic balance approximates (within the describing function's error, 10 %)."""
    H = ct.tf([3.0], [1.0, 3.0, 2.0, 0.0])
    amps = np.linspace(0.01, 3.0, 60)
    omega = np.logspace(-1, 1, 200)
    theirs = ct.describing_function_response(H, ct.relay_hysteresis_nonlinearity(1.0, 0.1),
                                             amps, omega)
    assert any(math.isnan(a) for a, _ in theirs.intersections)  # the defect avoided here
    ours = ct.describing_function_response(H, RelayHysteresis(1.0, 0.1), amps, omega)
    assert len(ours.intersections) == 1
    a, w = ours.intersections[0]
    assert abs(1 + H(1j * w) * RelayHysteresis(1.0, 0.1).describing_function(a)) < 1e-6
    lc = predict_limit_cycle(_third_order(), RelayHysteresis(1.0, 0.1), samples=None)
    assert w == pytest.approx(lc.omega, rel=0.1)


def test_relay_elements_a_method_cannot_treat_are_refused_by_name():
    with pytest.raises(ParameterError, match="method='df'.*hysteresis"):
        predict_limit_cycle(_third_order(), RelayHysteresis(1.0, 0.1), method="df")
    with pytest.raises(ParameterError, match="dead zone"):
        predict_limit_cycle(_third_order(), DeadZoneRelay(1.0, 0.1))
    with pytest.raises(ParameterError, match="band"):
        predict_limit_cycle(_third_order(), RelayHysteresis(1.0, 0.1), band=0.01)
