"""Simulation with the Stribeck and LuGre laws on any plant of the convention.

The plant side is that of :mod:`toolkit.simulation.simulator` (exact zero-order-hold
discretisation, eq. 4; the friction held over each step; the same inputs, results and
batch summaries); only the law differs (:mod:`toolkit.simulation.kernel_laws`,
:mod:`toolkit.simulation.kernel_stribeck`, :mod:`toolkit.simulation.kernel_lugre`).
:func:`toolkit.simulation.simulator.simulate` and
:func:`toolkit.simulation.simulator.simulate_batch` call
these functions when given a :class:`~toolkit.friction.laws.Stribeck` or
:class:`~toolkit.friction.laws.LuGre` law.

The LuGre step
--------------
LuGre is stiff: the bristle relaxes at a rate ``sigma0 |v| / g(v)`` and the contact is
a spring ``sigma0`` against the inertia (for the LuGre paper's unit mass a 50 Hz mode
and a relaxation rate of 1e5 1/s at 1 m/s). Over each step the bristle equation is
solved exactly (exponential update of z: stable for any relaxation rate), and the
friction held over the step is the step's average of ``sigma0 z + sigma1 dz/dt + sigma2
v``, linear in the end velocity, which the plant's one-step response ``v_{i+1} = v0 + g
T_i`` then fixes in closed form. The contact spring and dampers are therefore implicit
(for a mass on the bristle spring the step is dissipative at any dt: the update matrix
has determinant ``1 / (1 + dt^2 sigma0 / 2m)`` without damping), so no step blows up;
accuracy needs the step to resolve the pre-sliding mode, ``dt <= 2 pi /
(steps_per_contact_period * omega_b)`` with ``omega_b = sqrt(sigma0 g / dt)`` (g / dt
is the inverse inertia seen by the friction). A coarser step is resolved by
sub-stepping: the plant is discretised at ``dt / k`` and the result sampled back at
``dt`` (``substeps="auto"``, the default, picks k; an integer forces it).

By default (``events=True``; :mod:`toolkit.simulation.kernel_lugre`) the velocity is
taken linear over the step, the relaxation rate is read at the step's mean speed, and
a step whose velocity changes sign is split at the reversal (the kink of the rate in
``|v|``), each part with its own rate: second order in the step
(tests/simulation/test_lugre_located.py measures the order against an independent
stiff solution, scipy Radau). With ``events=False`` the step of
:mod:`toolkit.simulation.kernel_laws`: the velocity held at its end value for the
bristle, the reversals not located, first order (tests/simulation/test_laws_simulate.py).

The Stribeck step at the step boundaries
----------------------------------------
With ``events=False``: as the Karnopp step of :mod:`toolkit.simulation.simulator`
(stick test with Ts, a motion reaching zero within a step enters the band), with the
sliding friction ``g(v_i) sgn(v_i) +
sigma2 v_{i+1}`` (curve at the start of the step, viscous term implicit) and the
breakaway friction ``Ts`` (the curve's value at zero speed). First order in the step:
the curve read at the step's start is an explicit step on its negative damping, and
each event is resolved to one step.

The Stribeck step with its events located
-----------------------------------------
The default (``events=True``; :mod:`toolkit.simulation.kernel_stribeck`): the sliding
friction at the step's mean velocity (the curve linearised about v_i, the viscous term at the
midpoint while ``g sigma2 <= 1``), and each arrival at zero, stick and breakaway placed
at its instant inside the step on the exact zero-order-hold propagation
(:mod:`toolkit.simulation.substep`), as the Karnopp law's events are. Second order in
the step: tests/simulation/test_stribeck_events.py measures the order against an
event-driven reference written there.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from toolkit.core import checks as check
from toolkit.core.signature import keywords
from toolkit.errors import DivergenceError  # noqa: F401 (re-exported)
from toolkit.friction.laws import LuGre, Stribeck
from toolkit.linear.plant import check_plant
from toolkit.simulation.discrete import discretize, kept_samples, n_steps_for
from toolkit.simulation.engine import (
    RunOutput,
    build_result,
    raise_divergence,
    run_arrays,
    run_threaded,
)
from toolkit.simulation.inputs import cases_with_rate, initial_state, input_program, with_rate
from toolkit.simulation.results import (
    EXTRA_SIGNALS,
    BatchSummary,
    SimulationResult,
    WindowSummary,
    batch_summary,
    check_record,
    window_steps,
)
from toolkit.simulation.steps import resolving_step

__all__ = ["LawSimulationResult", "simulate_law", "simulate_law_batch", "lugre_substeps",
           "radau_reference", "STEPS_PER_CONTACT_PERIOD", "DivergenceError"]

#: steps per period of the LuGre pre-sliding mode below which a step is sub-divided
STEPS_PER_CONTACT_PERIOD = 20.0
_MAX_SUBSTEPS = 1000


@keywords
@dataclass(repr=False)
class LawSimulationResult(SimulationResult):
    """A :class:`~toolkit.simulation.simulator.SimulationResult` with the LuGre bristle state.

    Parameters
    ----------
    t, outputs, velocity, friction, applied, stuck, states, dt, inputs, law, state_labels
        As for :class:`~toolkit.simulation.simulator.SimulationResult`.
    input_labels, name, decimate
        As for :class:`~toolkit.simulation.simulator.SimulationResult`.
    bristle, substeps
        The attributes of the same names.

    Attributes
    ----------
    bristle : ndarray
        Bristle deflection z_i at t_i (rad or m; zeros for the Stribeck law).
    substeps : int
        Law steps per reported step.
    """

    bristle: np.ndarray | None = None
    substeps: int = 1


def _check_law(law):
    if not isinstance(law, Stribeck | LuGre):
        raise check.ParameterTypeError(
            "friction", f"friction must be a toolkit.friction.laws.Stribeck or LuGre law, got "
                        f"{type(law).__name__}")
    return law


@keywords
def lugre_substeps(law, dplant_g: float, dt: float) -> int:
    """Sub-steps that resolve the LuGre pre-sliding mode at step ``dt`` (1 for Stribeck).

    ``omega_b = sqrt(sigma0 g / dt)``, with ``g = Cv Bdf`` the plant's one-step velocity
    gain per unit friction (``g / dt`` is the inverse of the inertia seen by the
    friction); k is the least integer with ``dt / k <= 2 pi / (20 omega_b)``.

    Parameters
    ----------
    law : Stribeck or LuGre
        The law.
    dplant_g : float
        ``Cv Bdf`` of the plant discretised at ``dt``
        (:attr:`~toolkit.simulation.discrete.DiscretePlant.g`).
    dt : float
        The reporting step, s.

    Returns
    -------
    int

    See Also
    --------
    simulate_law
    """
    if not isinstance(law, LuGre):
        return 1
    wb = math.sqrt(law.sigma0 * dplant_g / dt)
    k = math.ceil(dt * wb * STEPS_PER_CONTACT_PERIOD / (2.0 * math.pi) - 1e-12)
    return max(1, k)


def _params(law, g, v_start):
    if isinstance(law, Stribeck):
        return 1, np.array([law.Tc, law.Ts, law.vs, law.delta, law.sigma2, law.vc, g, v_start])
    return 2, np.array([law.sigma0, law.sigma1, law.sigma2, law.Tc, law.Ts, law.vs,
                        law.delta, law.vc, g, v_start])


def _resolve_substeps(plant, law, dt, substeps):
    dplant = discretize(plant, dt)
    if substeps == "auto":
        k = lugre_substeps(law, dplant.g, dplant.dt)
    else:
        k = check.integer("substeps", substeps, minimum=1, what="'auto' or an integer >= 1")
    if k > _MAX_SUBSTEPS:
        raise check.ParameterError(
            "dt", f"dt={dt!r} is too coarse for the LuGre bristle dynamics of this plant: the "
            f"pre-sliding mode needs {k} sub-steps per step (more than {_MAX_SUBSTEPS}); "
            f"use dt <= {dt * _MAX_SUBSTEPS / k:.3g} s")
    return dplant, k


def _run(dfine, prog, nf, x0, law, z0, bound, store, lo, hi, sub=1, every=1,
         events=False) -> RunOutput:
    """One run of the Stribeck or LuGre loop (:mod:`toolkit.simulation.kernel_laws`, or
    with ``events`` :mod:`toolkit.simulation.kernel_stribeck` for the Stribeck law and
    :mod:`toolkit.simulation.kernel_lugre` for LuGre)."""
    from toolkit.simulation import kernel as _kernel  # numba: loaded once a run is made
    from toolkit.simulation import kernel_laws as _kernel_laws  # numba, as above

    MT, NT, bdf, dv, dyf, iv = dfine.kernel_arrays
    n, p, m = dfine.nstates, len(dfine.output_labels), len(dfine.exo_labels)
    v_start = float(dfine.C[iv] @ x0 + dv @ prog.samples(0, 1)[:, 0])
    kind, params = _params(law, dfine.g, v_start)
    Y, V, T, TD, extra, S, X, UO = run_arrays(kept_samples(nf, every), p=p, n=n, store=store,
                                              m=m, iv=iv, extra=1)
    Z = extra[0]  # the bristle deflection
    stats = np.empty((p + 2, 2))
    info = np.zeros(_kernel.NINFO, dtype=np.int64)
    ser = dfine.substep if events and kind == 1 and sub == 1 else None
    if ser is not None:
        from toolkit.simulation import kernel_stribeck as _stribeck  # numba, as above

        Z[:] = 0.0
        _stribeck.run_stribeck_events(MT, NT, bdf, dv, dyf, iv, prog.kinds, prog.par, prog.U,
                                      prog.G, prog.dt, nf, x0, params, bound, Y, V, T, TD, Z,
                                      S, X, UO, store, every, lo, hi, stats, info, ser.vx,
                                      ser.vu, ser.w, ser.g, ser.gd, ser.dvx, ser.dvu, ser.dg)
        return RunOutput(Y, V, T, TD, S, X, UO, stats, info, bristle=Z)
    if events and kind == 2:
        from toolkit.simulation import kernel_lugre as _lugre  # numba, as above

        _lugre.run_lugre_located(MT, NT, bdf, dv, dyf, iv, prog.kinds, prog.par, prog.U,
                                 prog.G, prog.dt, nf, x0, params, float(z0), bound, Y, V, T,
                                 TD, Z, S, X, UO, store, sub, every, lo, hi, stats, info)
        return RunOutput(Y, V, T, TD, S, X, UO, stats, info, bristle=Z)
    _kernel_laws.run_law_case(MT, NT, bdf, dv, dyf, iv, prog.kinds, prog.par, prog.U, prog.G,
                              prog.dt, nf, x0, kind, params, float(z0), bound, Y, V, T, TD, Z,
                              S, X, UO, store, sub, every, lo, hi, stats, info)
    return RunOutput(Y, V, T, TD, S, X, UO, stats, info, bristle=Z)


def _z0(law, z0):
    if z0 is None:
        return 0.0
    z = check.real_scalar("z0", z0)
    if isinstance(law, Stribeck) and z != 0.0:
        raise check.ParameterError("z0", f"z0 is the LuGre bristle state; the Stribeck law has "
                                         f"none, got z0={z0!r}")
    if isinstance(law, LuGre) and abs(z) > law.breakaway_deflection:
        raise check.ParameterError(
            "z0", f"z0 must satisfy |z0| <= Ts / sigma0 = {law.breakaway_deflection:g} (the "
                  f"largest bristle deflection), got {z0!r}")
    return z


@keywords
def simulate_law(plant, friction, duration: float, *, dt: float | None = None, inputs=None,
                 rate=None, x0=None, states: bool = False, z0=None, substeps="auto",
                 bound: float = 1e30, decimate: int = 1, record: str = "trace",
                 window=None, events: bool = True) -> LawSimulationResult | WindowSummary:
    """Simulate ``plant`` with a Stribeck or LuGre law (module docstring).

    Parameters
    ----------
    plant : control.StateSpace
        Continuous plant of the convention (input ``friction``, output ``velocity``).
    friction : Stribeck or LuGre
        The law, in the plant's coordinate and units.
    duration : float
        Run length, s (as for :func:`toolkit.simulation.simulator.simulate`).
    dt : float, optional
        Reporting step, s; default the step that resolves the dithers among ``inputs``
        (:func:`toolkit.simulation.steps.resolving_step`, 1 ms without one).
    inputs, rate, x0, states
        As for :func:`toolkit.simulation.simulator.simulate` (``rate=``, rad/s, is
        ``inputs["rate"]``; not both).
    z0 : float, optional
        Initial LuGre bristle deflection (rad or m), ``|z0| <= Ts / sigma0``; default 0.
    substeps : "auto" or int
        Law steps per reported step (LuGre: ``"auto"`` resolves the pre-sliding mode
        with 20 steps per period, :func:`lugre_substeps`; Stribeck: 1).
    bound : float
        Divergence bound on the states and the bristle, as for ``simulate``.
    decimate, record, window
        As for :func:`toolkit.simulation.simulator.simulate`: keep every ``decimate``-th reported
        step, or return only the window statistics of the reported steps.
    events : bool
        Stribeck: locate each stick, slip and reversal inside its step and take the
        sliding friction at the step's mean velocity (module docstring, "The Stribeck
        step with its events located"; second order in the step), the default.
        False: the step of :mod:`toolkit.simulation.kernel_laws` (first order, events
        at the step boundaries). LuGre: the second-order step with its velocity
        reversals (the kink of the bristle's relaxation rate in ``|v|``) located
        (module docstring, "The LuGre step"), the default; False: the first-order
        step of :mod:`toolkit.simulation.kernel_laws`.

    Returns
    -------
    LawSimulationResult or WindowSummary
        ``friction`` is T_i held over [t_i, t_i + dt) (the mean over the sub-steps),
        ``stuck`` says that the law stuck (Stribeck) or that the velocity at the step's
        end was within ``vc`` of zero (LuGre, which has no true stick).

    See Also
    --------
    toolkit.simulation.simulator.simulate : any law; it calls this one for these laws.
    simulate_law_batch : many cases.
    radau_reference : an independent stiff solution of the LuGre law.
    """
    inputs = with_rate(inputs, rate=rate)
    law = _check_law(friction)
    if not isinstance(events, bool | np.bool_):
        raise check.ParameterTypeError(
            "events", f"events must be True or False, got {events!r}")
    if dt is None:
        dt = resolving_step(plant, law, inputs=inputs, events=bool(events))[0]
    dplant, k = _resolve_substeps(plant, law, dt, substeps)
    n = n_steps_for(duration, dplant.dt)
    bound = check.positive("bound", bound)
    if not isinstance(states, bool | np.bool_):
        raise check.ParameterTypeError(
            "states", f"states must be True or False, got {states!r}")
    every, win = check_record(record, decimate=decimate, window=window, states=states)
    zi = _z0(law, z0)
    dfine = dplant if k == 1 else discretize(plant, dplant.dt / k)
    # constants, dithers and callables at the fine steps, arrays held over a coarse step
    prog = input_program(dplant, inputs, n, substeps=k, dt=dfine.dt)
    x = initial_state(dplant, x0)
    if record == "window":
        w = window_steps(n, dplant.dt, *win)
        run = _run(dfine, prog, n * k, x, law, zi, bound, 0, w.start * k, w.stop * k, k,
                   events=bool(events))
        if run.info[0] != 0:
            raise_divergence(dfine, run.info, bound=bound)
        names = (*dplant.output_labels, *EXTRA_SIGNALS)
        return batch_summary(names, stats=[run.stats], infos=[run.info], window=w,
                             dt=dplant.dt).case(0, dplant.dt, n)
    store = 2 if states else 1
    run = _run(dfine, prog, n * k, x, law, zi, bound, store, 0, 0, k, k * every,
               events=bool(events))
    if run.info[0] != 0:
        raise_divergence(dfine, run.info, bound=bound)
    return build_result(dplant, run, n=n, law=law, states=states, every=every,
                        cls=LawSimulationResult, bristle=run.bristle, substeps=k)


@keywords
def simulate_law_batch(plant, cases: Sequence[Mapping], duration: float, *, dt: float,
                       x0=None, workers: int = 2, friction=None, rate=None,
                       summary=(None, None), substeps="auto",
                       bound: float = 1e30, events: bool = True) -> BatchSummary:
    """Window statistics of many cases with Stribeck or LuGre laws, on threads.

    Parameters
    ----------
    plant : control.StateSpace
        As for :func:`simulate_law`.
    cases : sequence of dict
        Keys ``"friction"`` (a Stribeck or LuGre law; default ``friction``), ``"inputs"``
        and ``"x0"``, as for :func:`toolkit.simulation.simulator.simulate_batch`.
    duration, dt : float
        Run length and reporting step, s.
    x0, workers, friction, rate
        As for :func:`toolkit.simulation.simulator.simulate_batch`.
    summary : (t_start, t_end)
        Window of the statistics, s (either end may be None).
    substeps, bound, events
        As for :func:`simulate_law` (``"auto"``: each case its own count).

    Returns
    -------
    BatchSummary
        Statistics over the reported samples (every ``substeps``-th law step), as the
        results of :func:`simulate_law` would give them.

    See Also
    --------
    simulate_law : one run.
    toolkit.simulation.simulator.simulate_batch : any law; it calls this one for these
        laws.
    """
    cases = cases_with_rate(cases, rate=rate)
    workers = check.integer("workers", workers, minimum=1)
    if isinstance(cases, Mapping) or not isinstance(cases, Sequence) or len(cases) == 0:
        raise check.ParameterError(
            "cases", f"cases must be a non-empty sequence of dicts, got {cases!r:.80}")
    if not isinstance(summary, tuple | list) or len(summary) != 2:
        raise check.ParameterError(
            "summary", f"summary must be a (t_start, t_end) pair, got {summary!r}")
    bound = check.positive("bound", bound)
    if not isinstance(events, bool | np.bool_):
        raise check.ParameterTypeError(
            "events", f"events must be True or False, got {events!r}")
    laws = []
    for c, case in enumerate(cases):
        if not isinstance(case, Mapping):
            raise check.ParameterError(
                f"cases[{c}]", f"cases[{c}] must be a dict, got {type(case).__name__}")
        unknown = set(case) - {"friction", "inputs", "x0"}
        if unknown:
            raise check.ParameterError(
                f"cases[{c}]", f"cases[{c}] has unknown keys {sorted(unknown)!r}")
        try:
            laws.append(_check_law(case.get("friction", friction)))
        except TypeError as exc:
            raise check.ParameterTypeError(
                f"cases[{c}]", f"cases[{c}]: {exc}") from None
    dplant = discretize(plant, dt)
    ks = [_resolve_substeps(plant, law, dt, substeps)[1] for law in laws]
    n = n_steps_for(duration, dplant.dt)
    fine = {k: dplant if k == 1 else discretize(plant, dplant.dt / k) for k in set(ks)}
    w = window_steps(n, dplant.dt, summary[0], summary[1])
    prepared = []
    for c, case in enumerate(cases):
        try:
            U = input_program(dplant, case.get("inputs"), n, substeps=ks[c], dt=fine[ks[c]].dt)
            x = initial_state(dplant, case.get("x0", x0))
        except (ValueError, TypeError) as exc:
            raise type(exc)(f"cases[{c}]: {exc}") from None
        prepared.append((U, x))
    out: list = [None] * len(cases)

    def work(indices):
        for c in indices:
            U, x = prepared[c]
            k = ks[c]
            out[c] = _run(fine[k], U, n * k, x, laws[c], 0.0, bound, 0, w.start * k,
                          w.stop * k, k, events=bool(events))

    from toolkit.simulation import kernel_laws as _kernel_laws  # numba: loaded for a run

    compiled = bool(_kernel_laws.run_law_case.signatures)
    if events:
        from toolkit.simulation import kernel_lugre as _lugre  # numba, as above
        from toolkit.simulation import kernel_stribeck as _stribeck  # numba, as above

        compiled = (compiled and bool(_stribeck.run_stribeck_events.signatures)
                    and bool(_lugre.run_lugre_located.signatures))
    run_threaded(work, cases=len(cases), workers=workers, compiled=compiled)
    for c, res in enumerate(out):
        if res.info[0] != 0:
            raise_divergence(fine[ks[c]], res.info, bound=bound, where=f"cases[{c}]: ")
    names = (*dplant.output_labels, *EXTRA_SIGNALS)
    return batch_summary(names, stats=[res.stats for res in out],
                         infos=[res.info for res in out], window=w, dt=dplant.dt)


@keywords
def radau_reference(plant, friction, duration: float, *, inputs=None, rate=None, x0=None,
                    rtol: float = 1e-9, atol: float = 1e-12):
    """Independent stiff solution of a plant with the LuGre law (scipy Radau).

    The continuous equations of :class:`~toolkit.friction.laws.LuGre` on the continuous plant,
    ``x' = A x + B_f T + B_e u(t)``, ``T = -(sigma0 z + sigma1 z' + sigma2 v)``,
    integrated by ``scipy.integrate.solve_ivp(method="Radau")``
    with the analytic Jacobian. It shares nothing with the stepping of
    :func:`simulate_law` and is the reference of its tests and benchmark.

    Parameters
    ----------
    plant : control.StateSpace
        Plant of the convention, no feedthrough from exogenous inputs to ``velocity``.
    friction : LuGre
        The law, in the plant's coordinate and units.
    duration : float
        Length of the solution, s.
    inputs : dict of str to float or callable, optional
        Exogenous inputs: constants, or vectorised callables of t (s) such as a
        :class:`~toolkit.friction.dither.Dither`.
    rate : float or callable, optional
        The ``"rate"`` input (the tracking rate, rad/s), as ``inputs["rate"]`` (not both).
    x0 : array_like, optional
        Initial plant state (default zeros); the bristle starts at z = 0.
    rtol, atol : float
        Tolerances of the solver (atol applies to the plant states and, scaled by
        ``Tc / sigma0``, to the bristle).

    Returns
    -------
    (sol, C, labels)
        ``sol`` the ``OdeResult`` (``dense_output``; state = plant states then z),
        ``C`` the plant's output matrix, ``labels`` its output labels.

    See Also
    --------
    simulate_law : the stepped solution this one checks.
    """
    from scipy.integrate import solve_ivp  # loaded for this reference only

    inputs = with_rate(inputs, rate=rate)

    if not isinstance(friction, LuGre):
        raise check.ParameterTypeError(
            "friction", f"friction must be a toolkit.friction.laws.LuGre law, got "
                        f"{type(friction).__name__}")
    pm = check_plant(plant)
    A, B, C, D = pm.A, pm.B, pm.C, pm.D
    ex = list(pm.exogenous)
    names = [pm.inputs[j] for j in ex]
    u = np.zeros(len(ex))
    funcs = []
    for nm, val in (inputs or {}).items():
        if nm not in names:
            raise check.ParameterError(
                "inputs", f"inputs has an unknown input name {nm!r}; allowed: {names!r}")
        if callable(val):
            funcs.append((B[:, ex[names.index(nm)]], val))
        else:
            u[names.index(nm)] = check.real_scalar(f"inputs[{nm!r}]", val)
    if np.any(D[pm.velocity, ex] != 0.0):
        raise check.ParameterError(
            "plant", "plant must have no feedthrough from exogenous inputs to velocity")
    bf, be0, cv = B[:, pm.friction], B[:, ex] @ u, C[pm.velocity]

    def be(t):
        out = be0
        for col, f in funcs:
            out = out + col * float(np.asarray(f(np.array([t])))[0])
        return out
    L = friction
    s0, s1, s2 = L.sigma0, L.sigma1, L.sigma2
    n = A.shape[0]

    def parts(x, z):
        v = cv @ x
        r = v / L.vs
        e = math.exp(-abs(r) ** L.delta)
        g = L.Tc + (L.Ts - L.Tc) * e
        dg = -(L.Ts - L.Tc) * e * L.delta * abs(r) ** (L.delta - 1) * np.sign(v) / L.vs
        return v, g, dg

    def rhs(t, y):
        x, z = y[:n], y[n]
        v, g, _ = parts(x, z)
        zd = v - s0 * abs(v) * z / g
        return np.append(A @ x - bf * (s0 * z + s1 * zd + s2 * v) + be(t), zd)

    def jac(t, y):
        x, z = y[:n], y[n]
        v, g, dg = parts(x, z)
        dzd_dv = 1.0 - s0 * z * (np.sign(v) * g - abs(v) * dg) / g**2
        dzd_dz = -s0 * abs(v) / g
        J = np.zeros((n + 1, n + 1))
        J[n, :n] = dzd_dv * cv
        J[n, n] = dzd_dz
        dF_dx = (s1 * dzd_dv + s2) * cv
        J[:n, :n] = A - np.outer(bf, dF_dx)
        J[:n, n] = -bf * (s0 + s1 * dzd_dz)
        return J

    y0 = np.zeros(n + 1)
    if x0 is not None:
        y0[:n] = check.finite_array("x0", x0)
    scale = np.full(n + 1, atol)
    scale[n] = atol * L.Tc / L.sigma0
    sol = solve_ivp(rhs, (0.0, check.positive("duration", duration)), y0, method="Radau",
                    rtol=rtol, atol=scale, jac=jac, dense_output=True)
    if sol.status != 0:
        raise ArithmeticError(f"Radau reference failed: {sol.message}")
    return sol, C, pm.outputs
