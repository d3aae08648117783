"""The torque that keeps an inertial wheel moving through every reversal (paper section III).

With dither "the torque level at the wheel is raised [...] it varies harmonically. If the
amplitude of the driving torque T_d exceeds the friction torque, the telescope is moving
continuously and the limit cycling is overcome" (paper section III). This module makes
"exceeds" exact for the simplest wheel: an inertia ``J`` driven by an applied torque
``A_T sin(omega t + phi)`` against the friction law of eq. 1 (Coulomb torque ``Tc`` while
it slides, up to the stiction torque ``Ts`` while it is stuck).

Continuous motion is a periodic orbit with half-wave symmetry ``v(t + pi/omega) = -v(t)``
that never stops. Take a reversal (``v = 0``) at ``theta = omega t = 0``, the wheel moving
forward on ``0 < theta < pi``. There ``J omega dv/dtheta = A_T sin(theta + phi) - Tc``, so

    J omega v(theta) = A_T (cos phi - cos(theta + phi)) - Tc theta     (:func:`wheel_rate`)

and the next reversal at ``theta = pi`` requires ``2 A_T cos phi = pi Tc``
(:func:`reversal_phase`: the applied torque's impulse over the half period balances the
friction's). At a reversal the law of eq. 1a holds the wheel unless the applied torque
exceeds ``Ts``; on the orbit that torque is ``A_T sin phi = sqrt(A_T^2 - (pi Tc/2)^2)``
(:func:`torque_at_reversal`). So the wheel reverses without sticking if and only if

    A_T > sqrt(Ts^2 + (pi Tc / 2)^2)                                  (:func:`reversal_torque`)

For the describing-function model of the same inertia (first harmonic of the wheel rate
``a sin``, the relay's fundamental ``4 Tc/pi`` in phase with it, paper eq. 8 dither at
one frequency) the balance ``|j omega J + N(a)| a = A_T`` gives
``(omega J a)^2 = A_T^2 - (4 Tc/pi)^2`` (:func:`inertial_fundamental`), so the bound on
``A_T`` reads, on the inertial torque's fundamental,

    omega J a > sqrt(Ts^2 + (pi Tc / 2)^2 - (4 Tc / pi)^2)          (:func:`reversal_fundamental`)

Assumptions
-----------
- The wheel is a pure inertia at the dither frequency (no stiffness or damping other than
  the friction), driven by one sinusoid; the slow tracking rate is neglected (zero bias).
- Friction law of paper eq. 1 with a zero band ``vc = 0``: ``-Tc sgn(v)`` while moving,
  stuck while ``|T_d| <= Ts``; ``Ts >= Tc`` (eq. 3, ``Ts = a Tc`` with ``a >= 1``).
- The bound is for the existence of the non-stop periodic orbit; that the wheel reaches it
  from rest is checked numerically (tests), not proved here.
- :func:`reversal_fundamental` is exact only inside the describing-function model (it
  takes the relay's fundamental in phase with the rate's fundamental); on the exact orbit
  the rate's fundamental is not in phase with the square wave, and is smaller: at the
  bound the describing function's ``a`` is 1.208 times the exact orbit's fundamental,
  at 1.5 times the bound 1.055 times (Ts = 1.25 Tc; quadrature of :func:`wheel_rate`,
  tests/theory/test_theory_breakaway.py). Using the describing function's own ``a`` in it gives
  back exactly the bound on ``A_T``.

References
----------
.. [1] W. Gawronski and B. Parvin, "Radiotelescope low rate tracking using dither",
   JPL / AIAA 1997, eq. 1a-1b (friction law), eq. 3 (stiction), eq. 8 (sinusoidal
   dither), section III (continuous motion when the driving torque exceeds the friction).
.. [2] A. Gelb and W. E. Vander Velde, "Multiple-Input Describing Functions and
   Nonlinear System Design", McGraw-Hill 1968 (relay describing function ``4 Tc/(pi a)``).
.. [3] J. P. Den Hartog, "Forced vibrations with combined Coulomb and viscous
   friction", Trans. ASME 53 (1931) 107-115: steady non-stop motion of a mass under a
   harmonic force and dry friction (here without the spring and the viscous term).

Notes
-----
The paper gives the condition in words ("exceeds the friction torque"); the bound above
is stricter than ``A_T > Ts``: part of the applied torque's amplitude is spent at the
reversal on the impulse balance with the Coulomb torque. The forward motion on
``(0, pi)`` is positive throughout: ``dv/dtheta`` is positive at 0 (``A_T sin phi > Ts >=
Tc``), has one zero in ``(0, pi)`` (``sin(theta + phi)`` rises then falls) and is negative
at ``pi``, so ``v`` rises then falls between its zeros at 0 and ``pi``.
"""

from __future__ import annotations

from functools import lru_cache

import sympy as sp

from theory.describing import coulomb_describing_function
from theory.symbols import A, Tc, Ts, theta

__all__ = ["J", "omega", "A_T", "phi", "inertial_fundamental", "proofs", "registry",
           "relay_fundamental", "reversal_fundamental", "reversal_phase", "reversal_torque",
           "torque_at_reversal", "wheel_rate"]

#: wheel inertia at the friction point, kg m^2
J = sp.Symbol("J", positive=True)
#: angular frequency of the applied torque, rad/s
omega = sp.Symbol("omega", positive=True)
#: amplitude of the sinusoidal applied torque at the wheel, N m
A_T = sp.Symbol("A_T", positive=True)
#: phase of the applied torque at a reversal of the wheel, rad
phi = sp.Symbol("phi", real=True)


@lru_cache
def wheel_rate() -> sp.Expr:
    """``v(theta)``, rad/s: the inertia's rate after a reversal at ``theta = 0``.

    Solves ``J omega dv/dtheta = A_T sin(theta + phi) - Tc``, ``v(0) = 0`` (sympy
    ``dsolve``), the forward half period of the orbit (paper eq. 1a with ``v > 0``).
    """
    v = sp.Function("v")
    ode = sp.Eq(J * omega * v(theta).diff(theta), A_T * sp.sin(theta + phi) - Tc)
    return sp.expand(sp.dsolve(ode, v(theta), ics={v(0): 0}).rhs)


@lru_cache
def reversal_phase() -> sp.Expr:
    """Phase ``phi`` of the applied torque at a reversal on the non-stop orbit, rad.

    The solution of ``v(pi) = 0`` with a forward applied torque (``sin phi > 0``):
    ``acos(pi Tc / (2 A_T))``, real for ``A_T >= pi Tc / 2``.
    """
    sols = sp.solve(sp.Eq(wheel_rate().subs(theta, sp.pi), 0), phi)
    sample = {A_T: 3, Tc: 1}
    forward = [s for s in sols if sp.N(sp.sin(s).subs(sample)) > 0]
    if len(forward) != 1:  # pragma: no cover
        raise RuntimeError(f"no unique forward reversal phase among {sols}")
    return forward[0]


@lru_cache
def torque_at_reversal() -> sp.Expr:
    """Applied torque at a reversal on the non-stop orbit, N m: ``A_T sin phi``."""
    return sp.simplify(A_T * sp.sin(reversal_phase()))


@lru_cache
def reversal_torque() -> sp.Expr:
    """Smallest amplitude ``A_T`` (N m) for which the wheel reverses without sticking.

    Solves ``torque_at_reversal = Ts`` for ``A_T > 0``: ``sqrt(Ts^2 + (pi Tc/2)^2)``.

    Examples
    --------
    >>> from theory.breakaway import reversal_torque
    >>> reversal_torque()
    sqrt(pi**2*T_c**2 + 4*T_s**2)/2
    """
    sols = sp.solve(sp.Eq(torque_at_reversal(), Ts), A_T)
    if len(sols) != 1:  # pragma: no cover
        raise RuntimeError(f"no unique amplitude among {sols}")
    return sp.sqrt(sp.factor(sols[0] ** 2))


@lru_cache
def relay_fundamental() -> sp.Expr:
    """Amplitude of the fundamental of the Coulomb torque ``Tc sgn(a sin)``, N m.

    ``a N(a)`` with the relay's describing function
    :func:`theory.describing.coulomb_describing_function`: ``4 Tc / pi``, whatever the amplitude.
    """
    return sp.simplify(A * coulomb_describing_function())


@lru_cache
def inertial_fundamental() -> sp.Expr:
    """``omega J a`` (N m) of the describing-function model of the inertia.

    Harmonic balance of the first harmonic: the applied torque's phasor is
    ``(j omega J + N(a)) a``, so ``(omega J a)^2 + (a N(a))^2 = A_T^2``; solved for the
    wheel-rate amplitude ``a > 0`` and multiplied by ``omega J``.
    """
    a = A  # amplitude of the wheel rate's fundamental, rad/s
    balance = sp.Eq((omega * J * a) ** 2 + relay_fundamental() ** 2, A_T ** 2)
    sols = [s for s in sp.solve(balance, a) if sp.N(s.subs({A_T: 3, Tc: 1, J: 1, omega: 1})) > 0]
    if len(sols) != 1:  # pragma: no cover
        raise RuntimeError("no unique positive amplitude")
    return sp.simplify(omega * J * sols[0])


@lru_cache
def reversal_fundamental() -> sp.Expr:
    """``omega J a`` (N m) of the describing-function model at ``A_T = reversal_torque``.

    ``sqrt(Ts^2 + (pi Tc/2)^2 - (4 Tc/pi)^2)``, real for all ``Tc, Ts > 0``
    (``pi^2/4 > 16/pi^2``).
    """
    return sp.sqrt(sp.expand((inertial_fundamental() ** 2).subs(A_T, reversal_torque())))


def proofs() -> dict[str, sp.Expr]:
    """Identities that must simplify to 0 (tests assert each is exactly ``0``).

    - ``ode``: :func:`wheel_rate` satisfies its differential equation and ``v(0) = 0``;
    - ``half_period``: at the reversal phase the rate is zero again at ``theta = pi``;
    - ``torque``: the applied torque at a reversal is ``sqrt(A_T^2 - (pi Tc/2)^2)``;
    - ``bound``: at ``A_T = reversal_torque`` that torque equals ``Ts``;
    - ``bound_closed_form``: ``reversal_torque = sqrt(Ts^2 + (pi Tc/2)^2)``;
    - ``relay``: the relay's fundamental is ``4 Tc/pi`` (direct Fourier integral);
    - ``fundamental``: ``reversal_fundamental^2 = reversal_torque^2 - (4 Tc/pi)^2``;
    - ``symmetry``: the orbit's second half is the mirror image of the first:
      ``-v(theta - pi)`` solves the equation with the applied torque and friction
      reversed, so one half period fixes the periodic orbit.
    """
    v = wheel_rate()
    ph = reversal_phase()
    ode = sp.simplify(J * omega * sp.diff(v, theta) - (A_T * sp.sin(theta + phi) - Tc))
    at0 = sp.simplify(v.subs(theta, 0))
    # second half: theta in (pi, 2 pi), v < 0, friction +Tc; w(theta) = -v(theta - pi)
    w = -v.subs(theta, theta - sp.pi)
    mirror = sp.simplify(J * omega * sp.diff(w, theta) - (A_T * sp.sin(theta + phi) + Tc))
    fourier = sp.integrate(Tc * sp.sin(theta), (theta, 0, sp.pi)) * 2 / sp.pi
    return {
        "ode": ode + at0,
        "half_period": sp.simplify(v.subs(theta, sp.pi).subs(phi, ph)),
        "torque": sp.simplify(torque_at_reversal() - sp.sqrt(A_T ** 2 - (sp.pi * Tc / 2) ** 2)),
        "bound": sp.simplify(torque_at_reversal().subs(A_T, reversal_torque()) - Ts),
        "bound_closed_form": sp.simplify(reversal_torque()
                                         - sp.sqrt(Ts ** 2 + (sp.pi * Tc / 2) ** 2)),
        "relay": sp.simplify(relay_fundamental() - fourier),
        "fundamental": sp.simplify(reversal_fundamental() ** 2 - reversal_torque() ** 2
                                   + (4 * Tc / sp.pi) ** 2),
        "symmetry": mirror,
    }


def registry():
    """Generated functions of this module for :mod:`theory.codegen`."""
    return [("reversal_torque", (Tc, Ts), reversal_torque(),
             "Smallest applied-torque amplitude reversing an inertial wheel without "
             "sticking, N m: theory.breakaway.reversal_torque()."),
            ("reversal_fundamental", (Tc, Ts), reversal_fundamental(),
             "omega J a of the DF model of the inertia at that amplitude, N m: "
             "theory.breakaway.reversal_fundamental().")]
