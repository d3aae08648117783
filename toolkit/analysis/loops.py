"""The loop a dry-friction law closes: a plant checked and split for the limit-cycle analyses.

A plant in the toolkit's convention (docs/conventions.md: a continuous linear loop with
an input ``friction`` and an output ``velocity``, every other input exogenous and held
constant) is split into the :class:`~toolkit.analysis.orbit.Loop` that the exact and the
describing-function methods read: balanced, checked for a path from the friction to the
velocity and for a stable linear loop, and with the invariant directions of the state
(absolute angles that ramp) found. Every threshold is relative to a scale that the same
transfer function has in any realisation, so that no verdict depends on the state
coordinates.
"""

from __future__ import annotations

import contextlib
import contextvars
import math
from dataclasses import replace

import numpy as np

from toolkit.analysis.orbit import Loop, balance
from toolkit.core import checks as check
from toolkit.core import summary as _summary
from toolkit.core.signature import keywords
from toolkit.linear.eigen import eigenvalues
from toolkit.linear.plant import PlantMatrices, check_plant, plant_of

__all__ = ["ZERO_TOL", "MAX_DRIVE_RATIO", "FRICTION_SCALE", "model_parts", "friction_levels",
           "loop_name", "with_rate", "flip_friction_input", "shared_loops", "loop_from_plant",
           "split_loop", "check_friction_resolved", "check_loop_resolved", "relative_degree",
           "friction_gain_class", "sliding", "modal_loop", "REALISATIONS"]

#: relative size below which an eigenvalue of A counts as zero
ZERO_TOL = 1e-9
#: True skips the balancing of the realisation (a check that no verdict depends on it)
_NO_BALANCE = False


@keywords
def model_parts(plant, friction=None):
    """(plant, friction), taken from a model with ``.plant`` and ``.friction`` if needed.

    Parameters
    ----------
    plant : control.StateSpace, PlantMatrices or TelescopeModel
        The loop, or a model that carries its plant and friction law.
    friction : friction law, optional
        The law; omitted with a model, whose own law is taken.

    Returns
    -------
    tuple
        ``(plant, friction)``: the model's plant as checked matrices when it keeps them
        (:func:`toolkit.linear.plant.plant_of`).

    See Also
    --------
    friction_levels : the Coulomb and stiction levels of the law.
    """
    if friction is None:
        if hasattr(plant, "plant") and hasattr(plant, "friction"):
            return plant_of(plant), plant.friction
        raise check.ParameterTypeError(
            "friction", "friction is required unless plant is a model with .plant and "
                        ".friction (toolkit.models.telescope.gbt())")
    return plant, friction


@keywords
def friction_levels(friction):
    """The law's Coulomb level ``Tc`` and stiction ``Ts`` (``Ts = Tc`` when it has none).

    Parameters
    ----------
    friction : friction law
        A law with a Coulomb level ``Tc`` (a Karnopp law, a ``CoulombFriction``) and
        optionally a stiction level ``Ts >= Tc``.

    Returns
    -------
    tuple of float
        ``(Tc, Ts)``, N m.

    See Also
    --------
    model_parts : the plant and the law of a model.
    """
    Tc = getattr(friction, "Tc", None)
    if Tc is None:
        raise check.ParameterTypeError(
            "friction", f"friction must have a Coulomb level Tc (a Karnopp law or a "
                        f"CoulombFriction), got {friction!r}")
    Tc = check.positive("friction.Tc", Tc)
    Ts = getattr(friction, "Ts", None)
    Ts = Tc if Ts is None else check.positive("friction.Ts", Ts)
    if Ts < Tc:
        raise check.ParameterError(
            "friction", f"friction.Ts must be >= friction.Tc, got Ts={Ts!r} < Tc={Tc!r}")
    return Tc, Ts


@keywords
def loop_name(plant) -> str:
    """The name titles give the loop: a model's, else the plant's own (not the generated
    ``sys[7]`` of python-control).

    Parameters
    ----------
    plant : control.StateSpace, PlantMatrices or TelescopeModel
        The loop or its model.

    Returns
    -------
    str
        The display name, ``""`` when there is none.
    """
    return _summary.display_name(getattr(plant, "name", "")) or _summary.display_name(
        getattr(getattr(plant, "plant", None), "name", ""))


@keywords
def with_rate(inputs, *, rate=None):
    """The constant exogenous inputs with the tracking rate given by name added.

    Parameters
    ----------
    inputs : dict of str to float or None
        Constant exogenous inputs by input name.
    rate : float, optional
        The tracking rate, rad/s (> 0), for the plant's input ``rate``; None leaves
        ``inputs`` as they are.

    Returns
    -------
    dict or None
        ``inputs`` itself when ``rate`` is None, else a new dict with ``"rate"`` added.

    Raises
    ------
    ParameterError
        If ``rate`` is not a number > 0, or ``inputs`` holds a ``"rate"`` as well.
    """
    if rate is None:
        return inputs
    if inputs is not None and not isinstance(inputs, dict):
        raise check.ParameterTypeError(
            "inputs", f"inputs must be a dict of input name to constant, got "
                      f"{type(inputs).__name__}")
    if inputs and "rate" in inputs:
        raise check.ParameterError(
            "rate", f"rate is given twice, as rate={rate!r} and inputs['rate']="
                    f"{inputs['rate']!r}: give one of them")
    r = check.real_scalar("rate", rate)
    if r <= 0.0:
        raise check.ParameterError(
            "rate", f"rate must be > 0 (a tracking rate; the mirror image covers negative "
                    f"rates), got {rate!r}")
    return {**(inputs or {}), "rate": r}


@keywords
def flip_friction_input(plant):
    """The plant with its ``friction`` input negated (same signals, same names).

    Parameters
    ----------
    plant : control.StateSpace or PlantMatrices
        The loop; one without a ``friction`` input is returned as it is (the plant
        check names what is missing).

    Returns
    -------
    control.StateSpace or PlantMatrices
        Of the same kind as ``plant``.
    """
    if isinstance(plant, PlantMatrices):
        flip = np.where(np.arange(len(plant.inputs)) == plant.friction, -1.0, 1.0)
        return replace(plant, B=plant.B * flip, D=plant.D * flip)
    import control as ct  # a python-control plant only: the command line never loads it

    i = list(plant.input_labels).index("friction") if "friction" in plant.input_labels \
        else None
    if i is None:
        return plant  # check_plant names what is missing
    B, D = np.array(plant.B, dtype=float), np.array(plant.D, dtype=float)
    B[:, i] *= -1.0
    D[:, i] *= -1.0
    return ct.ss(plant.A, B, plant.C, D, plant.dt, inputs=list(plant.input_labels),
                 outputs=list(plant.output_labels), states=list(plant.state_labels))


#: the loops split by :func:`loop_from_plant` inside :func:`shared_loops`: a list of
#: (plant, inputs, loop), or None outside
_SHARED_LOOPS: contextvars.ContextVar = contextvars.ContextVar("shared_loops", default=None)


@keywords
@contextlib.contextmanager
def shared_loops():
    """Within the block, a plant (the same object) with the same inputs is checked and
    split for the friction law once, however many analyses read it.

    :func:`toolkit.design.selection.select_dither` runs its rate check and its no-dither
    analysis in one such block; outside, every call splits its plant afresh (a plant's
    matrices may change between calls).

    See Also
    --------
    loop_from_plant : the split that the block shares.
    """
    token = _SHARED_LOOPS.set([])
    try:
        yield
    finally:
        _SHARED_LOOPS.reset(token)


@keywords
def loop_from_plant(plant, *, inputs=None) -> Loop:
    """Check the plant against the convention and split it for the friction law (once
    per plant and inputs inside :func:`shared_loops`).

    Parameters
    ----------
    plant : control.StateSpace or PlantMatrices
        The loop in the toolkit's convention (inputs ``friction``, outputs ``velocity``).
    inputs : dict of str to float, optional
        Constant exogenous inputs; missing ones are zero.

    Returns
    -------
    Loop
        The balanced loop, as :func:`split_loop` gives it.

    See Also
    --------
    split_loop : the same split, never shared.
    shared_loops : a block in which a plant is split once.
    """
    shared = _SHARED_LOOPS.get()
    if shared is None:
        return split_loop(plant, inputs=inputs)
    for p, i, loop in shared:
        if p is plant and i == inputs:
            return loop
    loop = split_loop(plant, inputs=inputs)
    shared.append((plant, None if inputs is None else dict(inputs), loop))
    return loop


@keywords
def split_loop(plant, *, inputs=None) -> Loop:
    """Check the plant against the convention and split it for the friction law.

    The realisation is balanced first (a diagonal state scaling in powers of two,
    :func:`toolkit.analysis.orbit.balance`), and every threshold below is relative to a
    scale that the same transfer function has in any realisation (the spectral radius of
    A) or to the rounding noise of the quantity tested, so that the verdicts do not
    depend on the state coordinates.

    Parameters
    ----------
    plant : control.StateSpace or PlantMatrices
        The loop in the toolkit's convention (inputs ``friction``, outputs ``velocity``).
    inputs : dict of str to float, optional
        Constant exogenous inputs; missing ones are zero. A ``rate`` must be > 0.

    Returns
    -------
    Loop

    Raises
    ------
    ParameterError
        For a plant outside the convention, an unknown input, no path from the friction
        to the velocity, a chain of integrators or an unstable linear loop.

    See Also
    --------
    loop_from_plant : the same split, shared inside :func:`shared_loops`.
    """
    pm = check_plant(plant, name="plant")
    ins, outs = list(pm.inputs), list(pm.outputs)
    t = np.ones(pm.A.shape[0]) if _NO_BALANCE else balance(pm.A, pm.B, pm.C)
    A = pm.A * t[None, :] / t[:, None]
    B = pm.B / t[:, None]
    C = pm.C * t[None, :]
    D = pm.D
    i_f, i_v = pm.friction, pm.velocity
    inputs = {} if inputs is None else inputs
    if not isinstance(inputs, dict):
        raise check.ParameterTypeError(
            "inputs", f"inputs must be a dict of input name to constant, got "
                      f"{type(inputs).__name__}")
    u = np.zeros(len(ins))
    for k, val in inputs.items():
        if k not in ins or k == "friction":
            allowed = [x for x in ins if x != "friction"]
            if k == "rate":  # given as rate= or as inputs['rate']
                raise check.ParameterError(
                    "rate", f"the plant has no input 'rate' for a tracking rate; its "
                            f"exogenous inputs: {allowed}")
            raise check.ParameterError(
                "inputs", f"inputs has unknown key {k!r}; allowed: {allowed}")
        u[ins.index(k)] = check.real_scalar(f"inputs[{k!r}]", val)
    if "rate" in inputs and u[ins.index("rate")] <= 0.0:
        raise check.ParameterError(
            "inputs", f"inputs['rate'] must be > 0 (a tracking rate; the mirror image "
                      f"covers negative rates), got {inputs['rate']!r}")
    c = C[i_v]
    if relative_degree(A, B[:, i_f], c) > A.shape[0]:
        raise check.ParameterError(
            "plant", "plant has no relative degree from friction to velocity: every "
                     "Markov parameter C_v A^k B_f is zero, so the friction never reaches "
                     "the velocity it reads (a zero transfer function)")
    N0, lam, rho = _invariant_directions(A, c)
    nz = lam[np.abs(lam) > ZERO_TOL * rho]
    if nz.size and nz.real.max() > 1e-9 * rho:
        worst = nz[np.argmax(nz.real)]
        raise check.ParameterError(
            "plant", f"plant: the linear loop (friction removed) is unstable, "
                     f"eigenvalue {worst:.6g} of A has positive real part")
    return Loop(A, B, C, D, ins, outs, i_f, i_v, u, N0, t)


#: the forms in which the exact method may analyse a loop (``realisation=`` of
#: :func:`toolkit.analysis.limitcycle.predict_limit_cycle`)
REALISATIONS = ("given", "modal")
#: loops of at most this many states get their modal form in :data:`MODAL_WIDE_DIGITS`
#: decimal digits (mpmath), larger ones in long double. Measured on the built-in model
#: under a random dense transform of condition 1e4 (that of its eigenvectors then about
#: 6e7): in long double the modal form's friction-to-velocity response at 0.01 rad/s is
#: 4.4e-7 off and the largest multiplier 8.0e-9 from that of the plant mapped back in
#: 40 digits; in 40 digits 4.0e-11 (the modal form's rounding to double) and 8.1e-11.
#: The wide form costs about 0.1 s at 16 states and 0.35 s at 32 (long double: 5 ms).
MODAL_WIDE_STATES = 32
#: decimal digits of the wide modal form
MODAL_WIDE_DIGITS = 40
#: eigenvalues closer than this, relative to the spectral radius, count as a cluster,
#: for which :func:`modal_loop` keeps the given form (their eigenvectors are not
#: determined to the digits a modal form needs)
_CLUSTER = 1e-6


@keywords
def modal_loop(loop):
    """The loop in its real modal form, each mode balanced: a form that the transfer
    function fixes, whatever realisation it was given in.

    ``A`` becomes block diagonal, a real eigenvalue ``l`` as the entry ``l`` and a
    complex pair ``s +- j w`` as the block ``[[s, w], [-w, s]]``, built from the
    eigenvalues themselves (the eigenvalues of a matrix are computed backward-stably,
    ``W^-1 A W`` would add the rounding of an ill-conditioned product); ``B = W^-1 B``,
    ``C = C W`` with ``W`` the real eigenvectors, each mode's columns scaled so that its
    rows of ``B`` and columns of ``C`` have equal norms (the balanced scaling of one
    mode, which a similarity transform of the given realisation leaves unchanged up to a
    rotation inside a complex pair's block). A dense, ill-conditioned realisation is
    thereby brought back to the same well-scaled coordinates as a well-conditioned one,
    and the tolerances of the event searches and of the shooting, relative to the
    state's scale, mean the same in every realisation.

    Parameters
    ----------
    loop : Loop
        The split loop (:func:`split_loop`).

    Returns
    -------
    tuple
        ``(loop, note)``: the modal loop (its ``basis`` maps its states to the plant's)
        and None, or the loop as given and the reason it was kept: eigenvalues in a
        cluster (closer than 1e-6 of the spectral radius: repeated modes, whose
        eigenvectors are not determined) or eigenvectors too ill-conditioned (condition
        above 1e12).
    """
    A = loop.A
    n = A.shape[0]
    lam, V = np.linalg.eig(A)
    rho = float(np.abs(lam).max(initial=0.0)) or 1.0
    gap = np.where(np.eye(n, dtype=bool), np.inf, np.abs(lam[:, None] - lam[None, :]))
    pair = np.abs(lam[:, None] - np.conj(lam)[None, :])
    # a complex eigenvalue is apart from its own conjugate: only other clusters count
    close = (gap <= _CLUSTER * rho) & ~((pair <= _CLUSTER * rho) & (np.abs(lam.imag) >
                                                                     _CLUSTER * rho)[:, None])
    if np.any(close):
        return loop, (f"kept the given realisation: eigenvalues of A closer than "
                      f"{_CLUSTER:g} of the spectral radius (repeated modes)")
    import mpmath  # only here: the other analyses do not load it

    wide = n <= MODAL_WIDE_STATES
    with mpmath.workdps(MODAL_WIDE_DIGITS):
        W, Bm, Cm, blocks = _modal_columns(A, lam, V, rho, loop.B, loop.C, wide)
        cond = np.linalg.cond(W.astype(float))
        if not np.isfinite(cond) or cond > 1e12:
            return loop, (f"kept the given realisation: its eigenvectors have condition "
                          f"{cond:.3g} (a nearly defective A)")
        Am = np.zeros((n, n))
        i = 0
        for blk in blocks:  # balance each mode: its B rows and C columns of equal norm
            m = len(blk)
            bn = math.sqrt(float(np.sum(Bm[i:i + m] ** 2)))
            cn = math.sqrt(float(np.sum(Cm[:, i:i + m] ** 2)))
            if bn > 0.0 and cn > 0.0:
                f = math.sqrt(bn / cn)
                W[:, i:i + m] *= f
                Bm[i:i + m] /= f
                Cm[:, i:i + m] *= f
            if m == 2:
                Am[i:i + 2, i:i + 2] = [[float(blk[0]), float(blk[1])],
                                        [-float(blk[1]), float(blk[0])]]
            else:
                Am[i, i] = float(blk[0])
            i += m
    Bm, Cm = Bm.astype(float), Cm.astype(float)
    N0, _, _ = _invariant_directions(Am, Cm[loop.i_v])
    basis = W.astype(float) * (loop.scale[:, None] if loop.scale is not None else 1.0)
    return replace(loop, A=Am, B=Bm, C=Cm, N0=N0, basis=basis), None


def _modal_columns(A, lam, V, rho, B, C, wide):
    """The real eigenvectors ``W`` of ``A`` (column blocks in the order of ``lam``'s real
    parts), ``W^-1 B``, ``C W`` and the modes' blocks (an eigenvalue, or a complex pair's
    real and imaginary parts), each eigenpair refined by :func:`_refined_eigenpair`.

    ``wide``: in the digits of the enclosing ``mpmath.workdps`` (object arrays of mpmath
    numbers, ``W^-1 B`` by iterative refinement with residuals in those digits);
    otherwise in long double (``W^-1``
    from double precision refined by two Newton-Schulz steps).
    """
    n = A.shape[0]
    AL = _wide(A) if wide else A.astype(np.longdouble)
    cols, blocks = [], []
    done = np.zeros(n, dtype=bool)
    for k in np.argsort(lam.real, kind="stable"):
        if done[k]:
            continue
        lk = lam[k]
        if abs(lk.imag) > _CLUSTER * rho:
            j = int(np.argmin(np.where(done, np.inf, np.abs(lam - np.conj(lk)))))
            done[k] = done[j] = True
            v = V[:, k] if lk.imag > 0 else V[:, j]
            lk, v = _refined_eigenpair(A, AL, np.conj(lk) if lk.imag < 0 else lk, v, wide)
            cols.append(np.stack([_real(v), _imag(v)], axis=1))
            blocks.append((_real(lk), _imag(lk)))
        else:
            done[k] = True
            lk, v = _refined_eigenpair(A, AL, lk.real, V[:, k].real, wide)
            lk = _real(lk)
            if abs(lk) <= ZERO_TOL * rho:  # an integrator: exactly zero
                lk = 0 * lk
            cols.append(_real(v)[:, None])
            blocks.append((lk,))
    W = np.concatenate(cols, axis=1)
    if wide:  # W^-1 B by iterative refinement: residuals in the wide digits
        Wf, BL = W.astype(float), _wide(B)
        X = _wide(np.linalg.solve(Wf, B))
        for _ in range(3):
            X = X + _wide(np.linalg.solve(Wf, (BL - W @ X).astype(float)))
        return W, X, _wide(C) @ W, blocks
    Wi = np.linalg.inv(W.astype(float)).astype(np.longdouble)
    eye = np.eye(n, dtype=np.longdouble)
    for _ in range(2):
        Wi = Wi @ (2 * eye - W @ Wi)
    return W, Wi @ B.astype(np.longdouble), C.astype(np.longdouble) @ W, blocks


def _wide(M):
    """``M`` as an object array of mpmath numbers (exactly its double values)."""
    import mpmath

    M = np.asarray(M)
    make = mpmath.mpc if np.iscomplexobj(M) else mpmath.mpf
    return np.array([make(x) for x in M.ravel().tolist()], dtype=object).reshape(M.shape)


def _real(x):
    import mpmath

    if isinstance(x, np.ndarray) and x.dtype == object:
        return np.array([mpmath.re(e) for e in x.ravel()], dtype=object).reshape(x.shape)
    return mpmath.re(x) if isinstance(x, (mpmath.mpf, mpmath.mpc)) else np.real(x)


def _imag(x):
    import mpmath

    if isinstance(x, np.ndarray) and x.dtype == object:
        return np.array([mpmath.im(e) for e in x.ravel()], dtype=object).reshape(x.shape)
    return mpmath.im(x) if isinstance(x, (mpmath.mpf, mpmath.mpc)) else np.imag(x)


def _refined_eigenpair(A, AL, lam, v, wide, steps=3):
    """An eigenpair of ``A`` refined by Newton's method with residuals in wider
    arithmetic (``AL``: A as mpmath numbers with ``wide``, else in long double):
    ``(lambda, v)`` in that arithmetic, ``v`` normalised to 1 at its largest entry. The
    correction solves the bordered system ``[[A - lambda I, -v], [e_p^T, 0]]`` in double
    precision: each step gains the digits that system's condition leaves (about 8 on a
    dense transform of condition 1e4), to the wider arithmetic's."""
    import mpmath

    cplx = np.iscomplexobj(v) or np.iscomplexobj(lam)
    p = int(np.argmax(np.abs(v)))
    v = np.asarray(v) / v[p]
    if wide:
        vL, lL = _wide(v), (mpmath.mpc(lam) if cplx else mpmath.mpf(lam))
    else:
        ld = np.clongdouble if cplx else np.longdouble
        vL, lL = v.astype(ld), ld(lam)
    n = A.shape[0]
    dt = complex if cplx else float
    for _ in range(steps):
        r = AL @ vL - lL * vL
        M = np.zeros((n + 1, n + 1), dtype=dt)
        M[:n, :n] = A - dt(lL) * np.eye(n)
        M[:n, n] = -vL.astype(dt)
        M[n, p] = 1.0
        rhs = np.zeros(n + 1, dtype=dt)
        rhs[:n] = -r.astype(dt)
        try:
            d = np.linalg.solve(M, rhs)
        except np.linalg.LinAlgError:
            break
        vL = vL + (_wide(d[:n]) if wide else d[:n].astype(vL.dtype))
        lL = lL + (_wide(d[n:])[0] if wide else vL.dtype.type(d[n]))
    return lL, vL


#: largest ratio of an input's share of the steady state to the friction's share that
#: a prediction accepts: 1e-6 / (double-precision epsilon), about 4.5e9, so that the
#: friction's part of the state stays a million roundings above the rounding of the
#: state (assumed: the event searches and Newton steps lose a few digits each)
MAX_DRIVE_RATIO = 1e-6 / float(np.finfo(float).eps)


#: range of the friction's share of the steady state (``|c|max |x_f|max``, the velocity
#: scale of the balanced state that ``Tc`` alone moves) in which a prediction keeps its
#: digits. Measured on the two-mass example scaled by powers of ten: the exact period is
#: the same to 4 digits from 1e-300 up to 3e12, and drifts beyond 3e13 (event searches
#: with absolute tolerances); 1e9 keeps a factor 1000 of margin, 1e-200 keeps clear of
#: subnormal numbers. The GBT-like model at 0.3 mdeg/s has 1.0e-3.
FRICTION_SCALE = (1e-200, 1e9)


@keywords
def check_friction_resolved(plant, friction=None, *, rate=None, inputs=None) -> None:
    """Refuse constant inputs that drive ``plant`` so hard that ``friction`` is lost in
    rounding (the rule of :func:`~toolkit.analysis.limitcycle.predict_limit_cycle`; see
    :data:`MAX_DRIVE_RATIO`).

    Parameters
    ----------
    plant : control.StateSpace, PlantMatrices or TelescopeModel
        The loop (toolkit convention), or a model with ``.plant`` and ``.friction``.
    friction : Karnopp or CoulombFriction, optional
        The law; omitted with a model.
    rate : float, optional
        Tracking rate, rad/s (> 0), for the plant's input ``rate``; the same as
        ``inputs={"rate": rate}`` (not both).
    inputs : dict of str to float, optional
        Constant exogenous inputs; missing ones are zero.

    Raises
    ------
    ParameterError
        ``parameter="inputs['NAME']"`` for the input that drives the loop hardest, with
        the ratio and the largest value accepted. A plant that the exact method cannot
        split (no friction-to-velocity path, an unstable loop) raises its own
        ParameterError.

    See Also
    --------
    check_loop_resolved : the same rule on a loop already split.
    """
    plant, friction = model_parts(plant, friction)
    Tc, _ = friction_levels(friction)
    check_loop_resolved(loop_from_plant(plant, inputs=with_rate(inputs, rate=rate)), Tc=Tc)


@keywords
def check_loop_resolved(loop, *, Tc: float) -> None:
    """Refuse exogenous inputs so large that the friction is lost in rounding.

    The steady state of the loop is linear in its drives: ``x_k u_k`` from each
    exogenous input and ``x_f`` from the Coulomb friction ``Tc``. When an input's share
    exceeds the friction's by more than :data:`MAX_DRIVE_RATIO`, the events that decide
    stick and slip (``v = 0``, ``|Td| = Ts``) are differences of numbers equal to within
    rounding, and any verdict would be noise; the input is refused (ParameterError
    naming it, with the ratio and the largest value accepted). Loops whose friction or
    input has no steady state (it drives an integrator) are left to the methods.

    Parameters
    ----------
    loop : Loop
        The split loop (:func:`loop_from_plant`), its constant inputs included.
    Tc : float
        Coulomb friction level, N m.

    See Also
    --------
    check_friction_resolved : the same rule on a plant and its law.
    """
    try:
        xf, _ = loop.steady_ramp(Tc * loop.b)
    except np.linalg.LinAlgError:
        return
    # max-norms: a 2-norm squares its entries, which underflows for Tc ~ 1e-300
    cn = float(np.abs(loop.c).max(initial=0.0))
    friction_share = cn * float(np.abs(xf).max(initial=0.0))
    lo, hi = FRICTION_SCALE
    if not lo <= friction_share <= hi:
        raise check.ParameterError(
            "friction",
            f"friction: Tc = {Tc!r} N m moves the loop's steady velocity scale by "
            f"{friction_share:.3g} (balanced state), outside [{lo:g}, {hi:g}], where the "
            f"exact event searches keep their digits; express the model in units that "
            f"bring the friction's effect nearer 1 (SI for a telescope axis gives ~1e-3)")
    worst = None
    for k, name in enumerate(loop.input_names):
        u = float(loop.u_e[k])
        if k == loop.i_f or u == 0.0:
            continue
        try:
            xk, _ = loop.steady_ramp(loop.B[:, k])  # unit input: no overflow
        except np.linalg.LinAlgError:
            continue
        per_unit = cn * float(np.abs(xk).max(initial=0.0)) + abs(float(loop.D[loop.i_v, k]))
        ratio = abs(u) * (per_unit / friction_share)  # Python floats: inf, never a warning
        if worst is None or ratio > worst[0]:
            worst = (ratio, name, u, per_unit)
    if worst is None or worst[0] <= MAX_DRIVE_RATIO:
        return
    ratio, name, u, per_unit = worst
    limit = MAX_DRIVE_RATIO * friction_share / per_unit
    raise check.ParameterError(
        f"inputs[{name!r}]",
        f"inputs[{name!r}] = {u!r} drives the loop's steady state {ratio:.3g} times more "
        f"than the Coulomb friction Tc = {Tc:.6g} N m, beyond {MAX_DRIVE_RATIO:.3g} "
        f"(1e-6 / machine epsilon): the friction is lost in rounding and no stick or slip "
        f"event can be decided; |inputs[{name!r}]| must be <= {limit:.4g}")


def _invariant_directions(A, c):
    """Orthonormal basis of the directions d with ``A d = 0`` and ``c d = 0``.

    Shifting the state along such a direction changes neither the flow nor the velocity:
    the absolute angles of a tracking axis, which ramp. Zero eigenvalues are those below
    ``ZERO_TOL`` times the spectral radius; their eigenvectors are the right singular
    vectors of A for its smallest singular values. Returns ``(N0, eigenvalues, rho)``.

    Raises
    ------
    ValueError
        For a zero eigenvalue with fewer eigenvectors than its multiplicity (a chain of
        integrators, e.g. a double integrator of the torque).
    """
    n = A.shape[0]
    lam = eigenvalues(A)
    rho = float(np.abs(lam).max(initial=0.0)) or 1.0
    n_zero = int(np.sum(np.abs(lam) <= ZERO_TOL * rho))
    if n_zero == 0:
        return np.zeros((n, 0)), lam, rho
    _, sv, Vh = np.linalg.svd(A)
    small = sv[n - n_zero:]
    if small.max() > 1e-6 * sv[0]:
        raise check.ParameterError(
            "plant",
            f"plant: A has a zero eigenvalue of multiplicity {n_zero} (|eigenvalue| <= "
            f"{ZERO_TOL:g} x spectral radius {rho:.6g}) but only "
            f"{int(np.sum(sv <= 1e-6 * sv[0]))} independent null vector(s): a chain of "
            f"integrators (a repeated integrator, such as a free mass whose velocity "
            f"integrates the torque and whose position integrates the velocity); the "
            f"exact method needs an eigenvector for every zero eigenvalue. Use bounded "
            f"(error) coordinates")
    nullA = Vh[n - n_zero:].T
    cn = c @ nullA
    if np.linalg.norm(cn) <= 1e-9 * np.linalg.norm(c):  # nullA is orthonormal
        return nullA, lam, rho
    # the directions of the null space that the velocity does not see
    q, _ = np.linalg.qr(np.column_stack([cn, np.eye(n_zero)]))
    return nullA @ q[:, 1:n_zero], lam, rho


@keywords
def sliding(loop, *, Tc):
    """Steady sliding velocity (consistent sign) and its local stability.

    Parameters
    ----------
    loop : Loop
        The split loop, its constant inputs included.
    Tc : float or StribeckLevel
        Coulomb friction level, N m.

    Returns
    -------
    tuple
        ``(v, stable)``: the velocity of steady sliding under ``T = -Tc sgn v`` (NaN when
        no consistent sliding state exists) and whether it is locally stable.
    """
    for s in (1, -1):
        try:
            x, _ = loop.steady_ramp(loop.g - s * Tc * loop.b)
        except np.linalg.LinAlgError:
            return math.nan, False
        v = loop.velocity(x)
        if s * v > 1e-9 * (np.linalg.norm(loop.c) * np.linalg.norm(x) + abs(loop.dv)):
            lam = eigenvalues(loop.A)
            rho = np.abs(lam).max(initial=0.0)
            nz = lam[np.abs(lam) > ZERO_TOL * rho]
            stable = bool(nz.size == 0 or nz.real.max() < 0)
            # a zero eigenvalue the velocity sees (not an invariant direction) is not
            # asymptotically stable either
            return v, stable and int(np.sum(np.abs(lam) <= ZERO_TOL * rho)) == loop.N0.shape[1]
    return math.nan, False


@keywords
def friction_gain_class(loop) -> int:
    """+1, 0 or -1: the sign of ``C_v B_f`` (the first Markov parameter from friction to
    velocity), 0 when it is rounding noise (relative degree above one).

    Parameters
    ----------
    loop : Loop
        The split loop.

    See Also
    --------
    relative_degree : the first Markov parameter above its noise.
    """
    cb = loop.cb
    noise = float(np.abs(loop.c) @ np.abs(loop.b))
    if noise == 0.0 or abs(cb) <= 1e-12 * noise:
        return 0
    return 1 if cb > 0 else -1


@keywords
def relative_degree(A, b, c) -> int:
    """Relative degree from friction to velocity: the first Markov parameter
    ``c A^(r-1) b`` above its rounding noise (``n + 1`` for a zero transfer function).

    Parameters
    ----------
    A : ndarray, shape (n, n)
        State matrix.
    b : ndarray, shape (n,)
        Input column of the friction.
    c : ndarray, shape (n,)
        Output row of the velocity.

    See Also
    --------
    friction_gain_class : the sign of the first Markov parameter.
    """
    y = np.array(b, dtype=float)
    for r in range(1, A.shape[0] + 1):
        if abs(c @ y) > 1e-12 * (np.abs(c) @ np.abs(y)):
            return r
        y = A @ y
    return A.shape[0] + 1
