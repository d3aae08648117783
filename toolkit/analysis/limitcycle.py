"""Friction limit cycles of a linear loop: exact stick-slip orbits and describing functions.

Two predictions of the cycle a dry-friction law drives in a linear loop whose exogenous
inputs are held constant (a telescope tracking at a constant rate, a positioning loop
at a fixed set-point):

- :func:`predict_limit_cycle` with ``method="exact"``: the periodic orbit of the
  piecewise-linear system (slip with ``T = -Tc sgn v``, stick with the friction
  balancing the applied torque up to ``Ts``), found by shooting on the return map at
  zero-velocity events, with matrix exponentials and root-finding for the event times;
- ``method="df"``: harmonic balance with the describing function of Coulomb friction,
  the tracking rate entering as a bias (bias-plus-sinusoid describing function);
- :func:`critical_rate`: the tracking rate below which stick-slip appears.

The plant follows the toolkit's convention (docs/conventions.md): a continuous
``control.StateSpace`` with an input named ``friction`` (the friction torque T) and an
output named ``velocity`` (the rate v the law reads); every other input is exogenous.
The tracking rate is given as ``rate=`` (rad/s), any other constant input in
``inputs``. Results give frequencies in Hz (``frequency``) and angular frequencies in
rad/s (``omega``).

This module is the public face; the pieces are :mod:`toolkit.analysis.loops` (the
plant checked and split for the law), :mod:`toolkit.analysis.exact` (the stick-slip
orbit), :mod:`toolkit.analysis.harmonic` and :mod:`toolkit.analysis.describing` (the
describing-function prediction), :mod:`toolkit.analysis.results` (what they return) and
:mod:`toolkit.analysis.simulated` (the comparison with the reference simulator).

References
----------
.. [1] W. Gawronski and B. Parvin, "Radiotelescope low rate tracking using dither",
   JPL / AIAA 1997: eq. 1a-1b (friction law), eq. 3 (stiction Ts = a Tc), eq. 4
   (plant), eq. 5-7 (stick torque; its continuous form is used here).
.. [2] A. Gelb and W. E. Vander Velde, "Multiple-Input Describing Functions and
   Nonlinear System Design", McGraw-Hill 1968: sinusoidal and bias-plus-sinusoid
   describing functions, the Loeb stability criterion.
.. [3] H. Olsson and K. J. Astrom, "Friction generated limit cycles", IEEE TCST 9(4),
   2001: stick-slip orbits of friction loops computed from the hybrid flow.
"""


from __future__ import annotations

import math

import numpy as np

from toolkit.analysis.describing import sampled_loop
from toolkit.analysis.exact import ORBIT_SAMPLES, predict_exact
from toolkit.analysis.harmonic import predict_df
from toolkit.analysis.loops import (
    REALISATIONS,
    check_friction_resolved,
    check_loop_resolved,
    flip_friction_input,
    friction_levels,
    loop_from_plant,
    loop_name,
    modal_loop,
    model_parts,
    shared_loops,
    with_rate,
)
from toolkit.analysis.results import CriticalRate, LimitCycle, Motion, Orbit
from toolkit.analysis.simulated import SimulatedCycle, compare_with_simulation
from toolkit.core import checks as check
from toolkit.core.signature import keywords
from toolkit.core.threads import single_blas
from toolkit.friction.laws import LuGre, Stribeck
from toolkit.linear.plant import PlantMatrices

__all__ = ["Motion", "LimitCycle", "Orbit", "CriticalRate", "SimulatedCycle",
           "predict_limit_cycle", "critical_rate", "compare_with_simulation",
           "check_friction_resolved", "shared_loops", "sampled_exact_note", "ORBIT_SAMPLES"]


@keywords
@single_blas
def predict_limit_cycle(plant, friction=None, *, rate=None, inputs=None, method="exact",
                        x0=None, max_events=400, grid_step=None, max_phase_time=None,
                        samples=ORBIT_SAMPLES, omega=None, band=0.0, feedback=-1,
                        realisation="given"):
    """Predict the friction limit cycle of a linear loop with constant exogenous inputs.

    Parameters
    ----------
    plant : control.StateSpace or TelescopeModel
        Continuous linear loop (controller included, friction removed) with an input
        ``friction`` (torque T, N m) and an output ``velocity`` (rad/s) that the law
        reads, no feedthrough between them, of any relative degree (see Notes for what
        each method covers). Other inputs are exogenous. A model with ``.plant``
        and ``.friction`` (``toolkit.models.telescope.gbt()``) may be given instead, with
        ``friction`` omitted.
    friction : Karnopp, Stribeck or CoulombFriction
        The law: Coulomb level ``Tc`` (N m) and stiction ``Ts`` (N m, ``Ts = Tc`` when
        absent, which makes it a relay). The band ``vc`` of a Karnopp law is not used:
        the exact method is the continuous limit ``vc -> 0``. A Stribeck law is treated
        whole by both methods: the exact method integrates its slips on the curve with
        the viscous term (:mod:`toolkit.analysis.curve`, exponent ``delta >= 1``), the
        describing function is the curve's. A LuGre law: the exact method shoots on
        the smooth flow of the loop and the bristle (:mod:`toolkit.analysis.bristle`);
        the describing function refuses it (ParameterError).
    rate : float, optional
        The tracking rate, rad/s (> 0), for the plant's input ``rate`` (a telescope
        tracking, e.g. ``5.2e-6``); the same as ``inputs={"rate": rate}``, which it may
        not repeat.
    inputs : dict of str to float, optional
        Constant exogenous inputs, e.g. ``{"setpoint": 1.0}`` for a positioning loop;
        missing ones are zero. A ``rate`` among them must be > 0.
    method : {"exact", "df"}
        Exact stick-slip orbit, or describing-function harmonic balance.
    x0 : array_like, optional
        Start of the search for the exact orbit, in the plant's state coordinates. The
        default is rest, x = 0, as the reference simulator, except for an autonomous
        loop (every exogenous input zero), for which rest is an equilibrium: there the
        default is the describing function's cycle at its upward zero crossing, so that
        an existing cycle is found. The orbit found is the one that attracts from the
        start; ``notes`` says which start was used.
    max_events : int
        Zero-velocity events iterated before shooting (exact).
    grid_step : float, optional
        Grid step (s) on which event functions are bracketed; default pi / (8 w_max)
        with w_max the fastest oscillation of the slip and stick dynamics, and at most
        ``0.1 / |lambda|_min``.
    max_phase_time : float, optional
        Longest phase (s) before the verdict "sticks for good" / "sliding attracts";
        default 60 / (slowest decay rate of the dynamics).
    samples : int or None
        Samples of the analytic solution over one period (exact). The default 40000
        resolves the ringing of the pinion torque in each slip of the GBT model (4000
        left its peak-to-peak 3 % low); the cost is dominated by the shooting, not by
        the sampling. None: the verdict, period, multipliers and stuck fraction only,
        without sampling the orbit (``orbit`` None, ``amplitude`` NaN,
        ``peak_to_peak`` and ``drift`` empty), for callers that need the verdict.
    omega : array_like, optional
        Frequency grid (rad/s) for the Nyquist curve (df).
    band : float or "law"
        Velocity band (rad/s) at which a slip ends (exact). 0 (default) is the
        continuous law; ``"law"`` takes the Karnopp band ``vc``, as the discrete law of
        the paper (eq. 1a) and the reference simulator do: a slip that enters
        ``|v| <= vc`` sticks and the velocity is set to zero (the state is projected
        onto ``v = 0`` along the friction input, the impulse of that step).
    feedback : {-1, 1}
        How the plant's ``friction`` input is connected. -1 (default): the input
        receives the friction torque ``T = -F(v)``, ``F(v) = Tc sgn v`` the odd law,
        which is the toolkit's convention and python-control's negative feedback
        ``u = -F(y)`` of ``describing_function_response``. 1: the input receives
        ``+F(v)`` (a plant that subtracts the friction itself, or a positive-feedback
        loop); the analysis then flips the sign of that input, and every number is that
        of the plant as given.
    realisation : {"given", "modal"}
        The coordinates the exact method works in. "given" (default): the plant's own,
        balanced by a diagonal scaling in powers of two. "modal": the loop's real modal
        form with each mode balanced (:func:`toolkit.analysis.loops.modal_loop`), which
        the transfer function fixes: the period, peak-to-peak values and multipliers of
        a realisation under a dense, ill-conditioned similarity transform then agree
        with those of a well-conditioned one far more closely (docs/guide/limit-cycles.md
        gives the measured figures). A loop with repeated modes keeps the given form,
        with a note.

    Returns
    -------
    LimitCycle
        ``frequency`` in Hz, ``omega`` in rad/s.

    See Also
    --------
    critical_rate : the tracking rate below which the cycle appears.
    compare_with_simulation : the settled cycle of the reference simulator.
    check_friction_resolved : the rule on inputs that drown the friction in rounding.

    Notes
    -----
    Exact method. In slip with sign s the flow is ``x' = A x + B_e u_e - Tc s B_f``; a
    slip ends at the first ``t > 0`` with ``v = 0``. There the applied torque
    ``Td = C_v (A x + B_e u_e) / (C_v B_f)`` (the continuous analogue of the paper's
    eq. 6, the torque the friction must cancel to hold ``v' = 0``) decides: stick if
    ``|Td| <= Ts``, otherwise immediate reversal. In stick, ``x' = P (A x + B_e u_e)``
    with ``P = I - B_f C_v / (C_v B_f)``, which keeps ``v = 0``; breakaway when
    ``|Td| = Ts``, then slip in the direction of ``Td``. Each phase is an affine flow
    solved by the exponential of ``[[A, w], [0, 0]]``; event times are bracketed on a
    grid of the exact solution and located with Brent's method to about 1e-13 relative.
    The return map from one zero-velocity event to the next, ``k`` times (``k`` <= 12
    found by iterating from ``x0`` until the events repeat; a loose repeat shoots
    early, and its cycle is kept only if it is stable and the iteration approaches it),
    is solved for its fixed point by Newton's method in orthonormal coordinates on the
    section ``v = 0`` modulo
    the invariant directions (``A d = 0``, ``C_v d = 0``: absolute angles of a tracking
    axis, which ramp; their multiplier 1 is excluded by the coordinates). The
    Jacobian is exact: transition matrices ``e^{A_i tau_i}`` of the phases and
    saltation matrices at the events. Its eigenvalues are the multipliers; a stick
    phase makes one of them exactly zero (a shift of the stick-onset state along the
    stick flow only changes when the stick began), which does not affect stability.

    Near a critical rate the motion may settle to no cycle of at most 12 events (an
    unstable or quasi-periodic cycle, chaos); the result is then ``motion ==
    "irregular"``, ``exists`` False, with the reason.

    What the exact method covers. The flow above needs ``C_v B_f > 0`` (relative degree
    one, the friction decelerating the velocity it reads): only then can the friction
    hold ``v = 0``. For a Coulomb-only law (``Ts = Tc``, a relay) the exact method also
    covers every other loop, of any relative degree and either sign of ``C_v B_f``:
    nothing sticks, every zero crossing of ``v`` reverses the relay (the switching
    orbit of Tsypkin and Hamel), the reset at a crossing is the identity, and the
    saltation matrices give the exact Jacobian as before. A loop with stiction
    (``Ts > Tc``) and ``C_v B_f <= 0`` is outside the method: the result says so
    (``motion == "undecided"``) and ``method="df"`` applies. All decisions are
    independent of the realisation: the state is balanced by a diagonal scaling,
    zero eigenvalues are judged against the spectral radius, and ``C_v B_f`` against
    its own rounding noise.

    Describing function. The fundamental of ``Tc sgn(B + a sin theta)`` (bias ``B``:
    the mean velocity, fixed by the DC balance of the loop with the mean friction),
    ``1 + N_A(a, B) H(j w) = 0`` with ``H`` the transfer function from friction to
    velocity. Stiction cannot be represented by a describing function of a static law;
    ``Tc`` is used and the result says so. Stability by the Loeb criterion, applied to
    the equivalent-gain loop ``A - N_A B_f C_v``: its pair near ``j w`` must move into
    the left half-plane as the amplitude grows. Each output's peak-to-peak is that of
    its fundamental, ``2 a N_A |G_y(j w)|`` (``G_y`` from friction to the output).

    References
    ----------
    Gawronski and Parvin (1997), eq. 1a-1b, 4, 5-7; Gelb and Vander Velde (1968);
    Olsson and Astrom (2001). See the module docstring.

    Examples
    --------
    A PID-positioned mass with stiction 60 % above its Coulomb friction hunts about the
    set-point (the plant of :func:`toolkit.models.examples.pid_mass`):

    >>> from toolkit.models.examples import pid_mass
    >>> from toolkit.friction.karnopp import Karnopp
    >>> from toolkit.analysis.limitcycle import predict_limit_cycle
    >>> lc = predict_limit_cycle(pid_mass(), Karnopp(0.5, 0.8, 1e-7), inputs={"setpoint": 1.0})
    >>> lc.exists, lc.stable, lc.events_per_period
    (True, True, 2)
    >>> f"period {lc.period:.3f} s, position p-p {lc.peak_to_peak['position'] * 1e3:.2f} mm"
    'period 28.735 s, position p-p 94.83 mm'
    """
    method = check.choice("method", method, ("exact", "df"))
    if isinstance(feedback, bool) or feedback not in (-1, 1):
        raise check.ParameterError(
            "feedback", f"feedback must be -1 (the input receives T = -F(v)) or 1 (it "
                        f"receives +F(v)), got {feedback!r}")
    name = loop_name(plant)
    sampled = sampled_loop(plant) if method == "df" and feedback == -1 else None
    continuous_note = sampled_exact_note(plant) if method == "exact" else None
    plant, friction = model_parts(plant, friction)
    if feedback == 1:
        plant = flip_friction_input(plant)
    curve = _curve_law(friction, method)
    hysteresis = _relay_hysteresis(friction, method)
    Tc, Ts = (friction.b, friction.b) if hysteresis else friction_levels(friction)
    loop = loop_from_plant(plant, inputs=with_rate(inputs, rate=rate))
    check_loop_resolved(loop, Tc=Tc)
    realisation = check.choice("realisation", realisation, REALISATIONS)
    realisation_note = None
    if realisation == "modal" and method == "exact":
        loop, realisation_note = modal_loop(loop)
    if omega is not None:
        omega = np.sort(check.finite_array("omega", omega, positive_=True).ravel())
        if omega.size < 10:
            raise check.ParameterError(
                "omega", f"omega must hold at least 10 frequencies, got {omega.size}")
    if method == "df":
        if isinstance(friction, Stribeck | LuGre):  # the Stribeck curve's DF
            # law_analysis imports python-control: only for the Stribeck laws' DF
            from toolkit.friction.law_analysis import StribeckLevel

            Tc = StribeckLevel(friction)
        return _named(predict_df(loop, Tc=Tc, Ts=Ts, omega=omega, sampled=sampled), name)
    if x0 is not None:
        x0 = check.finite_array("x0", x0).ravel()
        if x0.size != loop.n:
            raise check.ParameterError(
                "x0", f"x0 must have {loop.n} entries (the plant's states), got "
                      f"{x0.size}")
        x0 = loop.from_plant(x0)  # into the loop's coordinates
    max_events = check.integer("max_events", max_events, minimum=10)
    if grid_step is not None:
        grid_step = check.positive("grid_step", grid_step)
    if max_phase_time is not None:
        max_phase_time = check.positive("max_phase_time", max_phase_time)
    if samples is not None:
        samples = check.integer("samples", samples, minimum=100)
    if hysteresis and not (isinstance(band, int | float) and band == 0):
        raise check.ParameterError(
            "band", f"band must be 0 for a relay with hysteresis (it switches at -+c, "
                    f"there is no stick band), got {band!r}")
    if isinstance(friction, LuGre):
        from toolkit.analysis.bristle import predict_bristle

        if band != 0.0:
            raise check.ParameterError(
                "band", f"band must be 0 for a LuGre law (it has no stick band: its "
                        f"bristle state is integrated), got {band!r}")
        return _named(predict_bristle(loop, law=friction, x0=x0, samples=samples), name,
                      continuous_note)
    if isinstance(band, str):
        check.choice("band", band, ("law",))
        band = getattr(friction, "vc", None)
        if band is None:
            raise check.ParameterError(
                "band", "band='law' needs a friction law with a band vc (Karnopp)")
    band = check.nonnegative("band", band)
    result = predict_exact(loop, Tc=Tc, Ts=Ts, x0=x0, max_events=max_events,
                           grid_step=grid_step, max_phase_time=max_phase_time,
                           samples=samples, band=band, law=curve, hysteresis=hysteresis)
    if realisation_note is not None:
        result.notes = (*result.notes, realisation_note)
    return _named(result, name, continuous_note)


def _relay_hysteresis(friction, method):
    """The hysteresis half-width of a relay with hysteresis (0.0 for any other law); the
    relay elements that a method cannot treat are refused by name."""
    name = type(friction).__name__
    if name not in ("RelayHysteresis", "DeadZoneRelay"):
        return 0.0
    # the elements subclass python-control's class: imported only when one is given
    from toolkit.friction.elements import DeadZoneRelay, RelayHysteresis

    if isinstance(friction, DeadZoneRelay):
        raise check.ParameterError(
            "friction", f"friction: method={method!r} does not treat a relay with a dead zone "
                        f"({friction!r}: a third, zero-output phase); use its describing "
                        f"function with control.describing_function_response")
    if isinstance(friction, RelayHysteresis) and method == "df":
        raise check.ParameterError(
            "friction", f"friction: method='df' does not treat a relay with hysteresis "
                        f"({friction!r}; its bias-plus-sinusoid describing function is not "
                        f"implemented); use method='exact' or its describing function with "
                        f"control.describing_function_response")
    return float(friction.c) if isinstance(friction, RelayHysteresis) else 0.0


def _curve_law(friction, method):
    """The Stribeck law whose curve the exact method integrates (None for a law whose
    slips are Coulomb friction); a law that a method cannot treat is refused by name."""
    if isinstance(friction, LuGre) and method == "df":
        raise check.ParameterError(
            "friction",
            f"friction: method={method!r} does not treat the LuGre law (its bristle "
            f"deflection is a state of the friction, which a static describing function "
            f"does not have); got {friction!r}. Use method='exact' (shooting on the smooth "
            f"flow of the loop and the bristle), or the describing function of its static "
            f"steady-state characteristic friction.stribeck")
    if isinstance(friction, Stribeck) and method == "exact":
        from toolkit.analysis.curve import check_curve_law

        if friction.Ts == friction.Tc and friction.sigma2 == 0.0:
            return None  # the curve is the constant Tc: the paper's law exactly
        return check_curve_law(friction, method=method)
    return None


def _named(result: LimitCycle, name: str, note: str | None = None) -> LimitCycle:
    result.name = name
    if note is not None:
        result.notes = (*result.notes, note)
    return result


@keywords
def sampled_exact_note(model) -> str | None:
    """What the exact method's result says on an axis whose controller is sampled, or
    None for any other model or plant.

    The exact orbit is that of the continuous loop: its flows are matrix exponentials of
    one continuous system between the friction's events, and a sampled controller (its
    zero-order hold and computation delay) is not one. What holds for the sampled loop
    is its describing function (``method="df"``, on ``z = exp(j w Ts)``) and the
    sampled simulator, which :func:`compare_with_simulation` runs for such a model.

    Parameters
    ----------
    model : object
        A model (``controller == "sampled"``) or a plant.
    """
    if getattr(model, "controller", "continuous") != "sampled":
        return None
    d = int(getattr(model, "delay_samples", 0))
    return (f"the exact orbit is the continuous loop's: this axis's controller is sampled "
            f"at {model.sample_rate:g} Hz with {d} sample{'s' if d != 1 else ''} of "
            f"computation delay and a zero-order hold, which the orbit does not model; for "
            f"the sampled loop the describing function (method \"df\", on z = exp(j w Ts)) "
            f"and the sampled simulator (compare_with_simulation) hold")


@keywords
@single_blas
def critical_rate(plant, friction=None, *, rate_input="rate", bracket=(1e-7, 1e-4),
                  inputs=None, method="exact", rtol=1e-3, **options):
    """The tracking rate below which a friction limit cycle appears.

    Bisection on the persistence of stick-slip from rest (exact: the hybrid flow from
    rest keeps returning to zero velocity, as a stable cycle or irregularly) or on a
    stable harmonic-balance solution (df), between a rate with stick-slip and one
    without.

    Parameters
    ----------
    plant : control.StateSpace or TelescopeModel
        As for :func:`predict_limit_cycle`.
    friction : Karnopp or CoulombFriction, optional
        The law (omitted with a model).
    rate_input : str
        Name of the plant input that carries the tracking rate.
    bracket : (float, float)
        Rates (rad/s), ``0 < lo < hi``: a cycle is expected at ``lo`` and none at ``hi``.
    inputs : dict, optional
        Other constant inputs.
    method : {"exact", "df"}
        The prediction bisected on, as for :func:`predict_limit_cycle`.
    rtol : float
        Relative width of the final bracket.
    **options
        Passed to :func:`predict_limit_cycle` (not ``rate``: the rate is what is
        searched).

    Returns
    -------
    CriticalRate

    See Also
    --------
    predict_limit_cycle : the prediction at one rate.

    Notes
    -----
    With the exact method the boundary is where the stick-slip motion reached from rest
    stops: its slip phase no longer returns to zero velocity (a grazing bifurcation).
    Near it the orbit may change period or lose stability without the motion becoming
    smooth (seen on the GBT-like model), so persistence, not the stability of one orbit,
    is bisected; pass ``band="law"`` to end slips at the law's band as the simulator
    does. Steady sliding is locally stable at every rate when the linear loop is
    stable and the sliding velocity is not zero, so below the boundary sliding and
    stick-slip coexist and the start decides; the result reports ``sliding_stable``.
    The boundary is assumed unique in the bracket.
    """
    plant, friction = model_parts(plant, friction)
    if "rate" in options:
        raise check.ParameterError(
            "rate", "critical_rate searches the rate: give the rates to bracket it "
                    "(bracket=(lo, hi)), not rate=")
    if not isinstance(rate_input, str):
        raise check.ParameterTypeError(
            "rate_input", f"rate_input must be an input name, got {rate_input!r}")
    try:
        lo, hi = bracket
    except (TypeError, ValueError):
        raise check.ParameterError(
            "bracket", f"bracket must be a pair (lo, hi) of rates, got {bracket!r}") from None
    lo = check.positive("bracket[0]", lo)
    hi = check.positive("bracket[1]", hi)
    if not lo < hi:
        raise check.ParameterError("bracket", f"bracket must satisfy lo < hi, got {bracket!r}")
    rtol = check.in_range("rtol", rtol, 0.0, 0.5, lo_open=True)
    base = dict(inputs or {})
    if rate_input in base:
        raise check.ParameterError(
            "inputs", f"inputs must not contain the rate input {rate_input!r}")
    names = list(plant.inputs if isinstance(plant, PlantMatrices)
                 else getattr(plant, "input_labels", None) or [])
    if not hasattr(plant, "A") or rate_input not in names:
        raise check.ParameterError(
            "rate_input", f"rate_input must name an input of the plant, got {rate_input!r}; "
                          f"inputs: {names}")
    evals = []
    if method == "exact":  # the verdict needs no sampled orbit
        options.setdefault("samples", None)

    def has_cycle(r):
        lc = predict_limit_cycle(plant, friction, inputs={**base, rate_input: r}, method=method,
                                 **options)
        ok = (lc.motion in ("cycle", "irregular")) if method == "exact" else bool(lc.exists)
        evals.append((r, ok))
        return ok, lc

    ok_lo, lc_lo = has_cycle(lo)
    ok_hi, _ = has_cycle(hi)
    if not ok_lo or ok_hi:
        return CriticalRate(math.nan, lo, hi, method, evals, lc_lo.sliding_stable, reason=(
            f"undecided: bracket must have a cycle at lo and none at hi, got cycle at "
            f"lo={ok_lo}, at hi={ok_hi}"))
    while hi - lo > rtol * lo:
        mid = math.sqrt(lo * hi)
        ok, lc = has_cycle(mid)
        if ok:
            lo, lc_lo = mid, lc
        else:
            hi = mid
    return CriticalRate(math.sqrt(lo * hi), lo, hi, method, evals, lc_lo.sliding_stable,
                        reason=("rate above which stick-slip from rest stops (its slip "
                                "phase no longer returns to zero velocity)"
                                if method == "exact" else
                                "rate above which harmonic balance has no stable solution"))

