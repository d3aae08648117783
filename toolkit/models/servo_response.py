"""The responses of an axis's sampled loop (:mod:`toolkit.models.servo`) from the
friction and the dither, on ``z = exp(j w Ts)`` with the zero-order hold and the
computation delay, the held dither's images, and the loop as the linear analyses read
it (:class:`SampledResponses`, registered in :mod:`toolkit.linear.sampled`).
"""

from __future__ import annotations

import math

import numpy as np

from toolkit.core import checks as check
from toolkit.core.signature import keywords
from toolkit.linear import sampled as _sampled_registry
from toolkit.models.servo import (
    controller_matrices,
    discrete_response,
    mechanics,
    sampled_closed_loop,
    sampled_systems,
    zoh,
)

__all__ = ["HYBRID_INPUTS", "hybrid_response", "held_images", "sampled_decay",
           "sampled_start_transient", "SampledResponses"]


#: the inputs :func:`hybrid_response` gives the responses to
HYBRID_INPUTS = ("friction", "dither")


def _hybrid_parts(model, w):
    """The pieces of the sampled loop's fundamental responses at ``w`` (rad/s): the
    mechanics' continuous responses, the closed loop's held drive per unit input and the
    hold's response (:func:`hybrid_response`)."""
    from toolkit.linear.freqresp import frequency_response

    mech = mechanics(model)
    Ts, d = mech.sample_period, mech.delay
    rows = np.vstack([mech.C, mech.S])
    G = frequency_response(mech.A, mech.B[:, :2], rows, w)  # (nw, outputs + 2, [f, drive])
    Ad, Bd = zoh(mech.A, mech.B[:, 1], Ts)
    z = np.exp(1j * w * Ts)
    P = discrete_response(Ad, Bd, mech.S, z)  # held drive -> sampled sensors, (nw, 2)
    Ac, Bc, Cc, Dc = controller_matrices(mech, Ts)
    M = z[:, None, None] * np.eye(2)[None] - Ac[None]
    X = np.linalg.solve(M, np.broadcast_to(Bc, (len(z), 2, 4)))
    K = np.einsum("n,fnm->fm", Cc, X) + Dc[None]  # controller, inputs [e, w, r, d]
    zd = z ** (-d)
    den = 1.0 - zd * np.einsum("fm,fm->f", K[:, :2], P)
    ns = mech.C.shape[0]
    U_f = zd * np.einsum("fm,fm->f", K[:, :2], G[:, ns:, 0]) / den
    U_d = zd * K[:, 3] / den
    wT = w * Ts
    hold = np.where(wT > 0, (1.0 - np.exp(-1j * wT)) / np.where(wT > 0, 1j * wT, 1.0), 1.0)
    return mech, G, U_f, U_d, hold


@keywords
def hybrid_response(model, omega, *, input_names=HYBRID_INPUTS, outputs=None) -> np.ndarray:
    """The fundamental responses of the sampled loop from the friction and the dither to
    the model's outputs at ``omega`` (rad/s), the loop evaluated at ``z = exp(j w Ts)``
    with the zero-order hold and the computation delay.

    The continuous mechanics ``G(s)`` take the friction torque (continuous) and the held
    drive; the controller ``K(z)`` (:func:`controller_matrices`) reads the sensors and the
    dither at the sampling instants, and its drive is applied ``d`` samples later and held
    (``z^-d``; the hold's fundamental ``(1 - exp(-j w Ts)) / (j w Ts)``, the sinc
    attenuation ``sin(w Ts / 2) / (w Ts / 2)`` and the phase ``-w Ts / 2``). With
    ``P(z)`` the hold's equivalent of the drive to the sensors (exact: it holds every
    image of the held drive), a component ``F exp(j w t)`` of the friction and ``D`` of
    the dither give the applied drive and an output ``y``::

        U = z^-d (K_y(z) G_sf(j w) F + K_d(z) D) / (1 - z^-d K_y(z) P(z))
        y = G_yf(j w) F + G_yu(j w) hold(w) U

    Assumed (the describing function's own assumption, stated here for the sampled
    loop): the sensors' samples see the friction's component at ``w`` only, not its
    images at ``w + m 2 pi / Ts`` (there is none: the friction is continuous), and the
    outputs are given at ``w`` only; the held drive's images at ``w + m 2 pi / Ts``
    reach the outputs too, attenuated by the hold and the mechanics' roll-off
    (:func:`held_images` gives them). As ``Ts -> 0`` every response tends to the
    continuous loop's (tests/models/test_servo_analyses.py).

    Parameters
    ----------
    model : toolkit.models.telescope.TelescopeModel
        The axis, its controller sampled at ``sample_rate`` (a continuous one is
        evaluated as if it were sampled, without delay).
    omega : array_like
        Angular frequencies, rad/s, > 0.
    input_names : sequence of str
        Among :data:`HYBRID_INPUTS`.
    outputs : sequence of str, optional
        Among :data:`toolkit.models.schema.OUTPUTS` (default all of them).

    Returns
    -------
    numpy.ndarray
        Complex, shape ``(len(omega), len(outputs), len(input_names))``, as
        :func:`toolkit.linear.freqresp.frequency_response`.
    """
    from toolkit.models.schema import OUTPUTS

    w = check.finite_array("omega", omega, positive_=True).reshape(-1)
    outputs = OUTPUTS if outputs is None else tuple(outputs)
    for name, given, allowed in (("input_names", input_names, HYBRID_INPUTS),
                                 ("outputs", outputs, OUTPUTS)):
        for x in given:
            if x not in allowed:
                raise check.ParameterError(
                    name, f"{name} holds {x!r}; allowed: {', '.join(allowed)}")
    mech, G, U_f, U_d, hold = _hybrid_parts(model, w)
    oo = [OUTPUTS.index(o) for o in outputs]
    H = np.zeros((w.size, len(oo), len(input_names)), complex)
    for j, name in enumerate(input_names):
        drive = hold * (U_f if name == "friction" else U_d)
        H[:, :, j] = G[:, oo, 1] * drive[:, None]
        if name == "friction":
            H[:, :, j] += G[:, oo, 0]
    return H


@keywords
def held_images(model, omega, *, images: int = 20, output: str = "velocity") -> np.ndarray:
    """The images of a held, sampled dither at ``omega`` (rad/s) on an output: per unit
    dither amplitude, the output's phasors at ``w + m 2 pi / Ts`` for ``m = +-1`` to
    ``+-images`` (the held drive's components there, ``hold(w_m) U_d``, through the
    continuous mechanics; :func:`hybrid_response` gives the fundamental, ``m = 0``).

    Parameters
    ----------
    model : toolkit.models.telescope.TelescopeModel
        The axis.
    omega : array_like
        Angular frequencies, rad/s, > 0.
    images : int
        Images on each side, >= 1.
    output : str
        One of :data:`toolkit.models.schema.OUTPUTS`.

    Returns
    -------
    numpy.ndarray
        Complex, shape ``(len(omega), 2 images)``: ``m = 1, -1, 2, -2, ...``.
    """
    from toolkit.linear.freqresp import frequency_response
    from toolkit.models.schema import OUTPUTS

    w = check.finite_array("omega", omega, positive_=True).reshape(-1)
    images = check.integer("images", images, minimum=1)
    if output not in OUTPUTS:
        raise check.ParameterError("output", f"output = {output!r}; allowed: "
                                             f"{', '.join(OUTPUTS)}")
    mech, _, _, U_d, _ = _hybrid_parts(model, w)
    Ts = mech.sample_period
    ws = 2 * math.pi / Ts
    m = np.array([s * k for k in range(1, images + 1) for s in (1, -1)], float)
    wm = w[:, None] + m[None, :] * ws  # (nw, 2 images)
    num = 1.0 - np.exp(-1j * w * Ts)
    hold = num[:, None] / (1j * wm * Ts)
    row = mech.C[OUTPUTS.index(output)][None]
    G = frequency_response(mech.A, mech.B[:, 1], row, np.abs(wm).ravel())[:, 0, 0]
    G = G.reshape(wm.shape)
    G = np.where(wm < 0, np.conj(G), G)  # G(-j w) = conj G(j w): a real system
    return G * hold * U_d[:, None]


@keywords
def sampled_decay(model, k: float, *, outputs=None) -> float:
    """The slowest decay of the sampled averaged loop ``T = k v``: the largest
    ``log |z| / Ts`` (1/s; negative: every mode the outputs see decays) among the poles
    ``z`` of the loop at the sampling instants with the viscous friction closed in the
    continuous mechanics (:func:`toolkit.models.servo.sampled_closed_loop`, hold and
    delay included) that ``outputs`` see.

    A pole ``z`` of the sampled loop decays as ``|z|^(t / Ts) = exp(t log|z| / Ts)``:
    the rate is that of a continuous pole of real part ``log |z| / Ts``, so that the
    design's settling constraint (rate < 0) and its start-up decay read the sampled loop
    as they read the continuous one. A mode counts as seen when its unit eigenvector's
    share in an output row exceeds 1e-9 of the row's norm (the continuous loop's test);
    the delay line's poles at ``z = 0`` (no decay rate) and modes no output sees do
    not count.

    Parameters
    ----------
    model : toolkit.models.telescope.TelescopeModel
        The axis, its controller sampled.
    k : float
        The viscous gain, N m s/rad (negative: the friction opposes the rate).
    outputs : sequence of str, optional
        Among :data:`toolkit.models.schema.OUTPUTS` (default all of them).

    Returns
    -------
    float
        The rate, 1/s (``-inf`` when no output sees any mode).
    """
    from toolkit.models.schema import OUTPUTS

    outputs = OUTPUTS if outputs is None else tuple(outputs)
    for x in outputs:
        if x not in OUTPUTS:
            raise check.ParameterError(
                "outputs", f"outputs holds {x!r}; allowed: {', '.join(OUTPUTS)}")
    k = check.real_scalar("k", k)
    mech = mechanics(model)
    A, _ = sampled_closed_loop(model, friction_gain=-k)
    nm = mech.C.shape[1]
    C = np.zeros((len(outputs), A.shape[0]))
    C[:, :nm] = mech.C[[OUTPUTS.index(o) for o in outputs]]
    lam, V = np.linalg.eig(A)
    V = V / np.linalg.norm(V, axis=0)
    norms = np.maximum(np.linalg.norm(C, axis=1), 1e-300)
    seen = ((np.abs(C @ V) / norms[:, None]).max(axis=0) > 1e-9) & (np.abs(lam) > 1e-300)
    if not np.any(seen):
        return -math.inf
    return float(np.log(np.abs(lam[seen])).max() / mech.sample_period)


@keywords
def sampled_start_transient(model, k: float, *, rate: float, outputs, t0: float,
                            t1: float) -> np.ndarray:
    """The largest start-up transient of each output in the sampled averaged loop.

    Largest ``|y - y_ss|`` over ``t0 <= t <= t1`` (s) of each output's start-up
    transient in the sampled averaged loop ``T = k v``: the loop at its sampling
    instants (:func:`toolkit.models.servo.sampled_systems`, hold and delay included)
    from rest with the tracking rate on, ``x_n = (I - A^n)(I - A)^-1 B r``, so that the
    transient is ``-C A^n (I - A)^-1 B r`` at the samples ``n = t / Ts`` (101 points
    over the window, rounded to samples); inf when a pole the outputs see lies on or
    outside the unit circle (as the continuous loop's ``Re >= 0``).

    Parameters
    ----------
    model : toolkit.models.telescope.TelescopeModel
        The axis, its controller sampled.
    k : float
        The viscous gain, N m s/rad.
    rate : float
        The tracking rate, rad/s.
    outputs : sequence of str
        Among :data:`toolkit.models.schema.OUTPUTS`.
    t0, t1 : float
        The window, s from the start.

    Returns
    -------
    numpy.ndarray
        One peak per output, in the output's unit.
    """
    from toolkit.models.schema import OUTPUTS

    k = check.real_scalar("k", k)
    sysd = sampled_systems(model, friction_gain=-k)["closed_loop"]
    A, B = np.asarray(sysd.A), np.asarray(sysd.B)[:, 0] * float(rate)
    C = np.asarray(sysd.C)[[OUTPUTS.index(o) for o in outputs]]
    Ts = float(sysd.dt)
    lam, V = np.linalg.eig(A)
    w = np.linalg.solve(V, np.linalg.solve(np.eye(A.shape[0]) - A, B))  # modal (I-A)^-1 B r
    CV = C @ V
    Vn = V / np.linalg.norm(V, axis=0)
    seen = (np.abs(C @ Vn) / np.maximum(np.linalg.norm(C, axis=1), 1e-300)[:, None]
            ).max(axis=0) > 1e-9
    if np.any(seen & (np.abs(lam) >= 1.0)):
        return np.full(len(outputs), np.inf)
    n = np.unique(np.round(np.linspace(t0, t1, 101) / Ts))
    with np.errstate(under="ignore"):
        powers = lam[:, None] ** n[None, :]  # (modes, samples)
    y = -(CV * w[None, :]) @ powers
    return np.abs(y.real).max(axis=1)


@keywords
class SampledResponses:
    """A model's sampled loop as :class:`toolkit.linear.averaged.LinearLoop` reads it
    (registered in :mod:`toolkit.linear.sampled`): called ``(w, inputs, outputs)``, its
    responses (:func:`hybrid_response`); :meth:`averaged`, the averaged loop at the
    sampling instants (:func:`sampled_systems`).

    Parameters
    ----------
    model : toolkit.models.telescope.TelescopeModel
        The axis, its controller sampled.
    """

    def __init__(self, model):
        self.model = model

    def __call__(self, w, inputs, outputs):
        return hybrid_response(self.model, w, input_names=inputs, outputs=outputs)

    def averaged(self, k: float):
        """The loop with the viscous friction ``T = k v`` closed, sampled: a
        python-control discrete-time system (``sampled_systems(...)["closed_loop"]``).

        Parameters
        ----------
        k : float
            The viscous gain, N m s/rad (negative: the friction opposes the rate).
        """
        return sampled_systems(self.model, friction_gain=-k)["closed_loop"]

    def start_transient(self, k: float, *, rate: float, outputs, t0: float,
                        t1: float) -> np.ndarray:
        """The sampled averaged loop's start-up transient peaks
        (:func:`sampled_start_transient`).

        Parameters
        ----------
        k : float
            The viscous gain, N m s/rad.
        rate : float
            The tracking rate, rad/s.
        outputs : sequence of str
            The outputs.
        t0, t1 : float
            The window, s.
        """
        return sampled_start_transient(self.model, k, rate=rate, outputs=outputs, t0=t0,
                                       t1=t1)

    def slowest_decay(self, k: float, outputs) -> float:
        """The slowest decay of the sampled averaged loop ``T = k v`` that ``outputs``
        see, 1/s (:func:`sampled_decay`).

        Parameters
        ----------
        k : float
            The viscous gain, N m s/rad.
        outputs : sequence of str
            The outputs whose modes count.
        """
        return sampled_decay(self.model, k, outputs=outputs)


_sampled_registry.register(SampledResponses)
