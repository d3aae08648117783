"""The servo of a telescope axis as a real antenna control unit runs it: sampled
position and rate loops with a computation delay and a zero-order hold on the drive
command, an encoder of finite resolution, a noisy rate sensor and the wind.

The axis model of :mod:`toolkit.models.telescope` closes both PI loops continuously.
This module splits the same loop into its continuous *mechanics* (motors, gears,
wheels, trucks, structure: every state but the two controller integrals) and its
*controller*, and builds what the analyses need from the two:

- :func:`mechanics`: the continuous mechanics with the drive torque, the friction, the
  rate command (the states are relative to the commanded trajectory) and the wind as
  inputs, and the sensors (encoder, motor tachometer) as outputs;
- :func:`controller_matrices`: the controller as a discrete state-space system at its
  sample period (or at the simulation step for a continuous controller reading a
  quantised or noisy sensor, see below);
- :func:`sampled_responses` and :func:`sampled_margins`: the open-loop responses and
  the margins of the sampled loops, on ``z = exp(j 2 pi f Ts)``;
- :func:`sampled_closed_loop`: the closed loop at the sampling instants (its poles,
  the loop's stability) and, as python-control discrete-time systems,
  :func:`sampled_systems`.

The runs of this servo are in :mod:`toolkit.models.servo_track`, the linear
prediction of its random errors in :mod:`toolkit.models.servo_predict`.

Assumptions, each stated where it is used:

- *Sampled controller* (``controller = "sampled"``): both PI loops run at ``Ts = 1 /
  sample_rate``. Each integral is the zero-order-hold equivalent of its continuous
  one, ``Ki Ts / (z - 1)`` (the integral of a sampled error held over the period),
  the position loop's output feeds the rate loop in the same sample, and the drive
  torque computed from the samples at ``t_k`` is held (zero-order hold) over
  ``[t_(k+d), t_(k+d+1))``, ``d`` the computation delay in samples (``z^-d``). The
  rate command and the dither are read at the sampling instants: the dither reaches
  the drives as a held, sampled waveform.
- ``computation_delay`` must be a whole number of samples (within 1e-6), and zero for a
  continuous controller (a pure delay has no finite state-space form).
- *Encoder*: the position loop reads the absolute azimuth (the commanded angle, from 0
  at t = 0, plus the encoder error) rounded to the nearest multiple of
  ``encoder_resolution``; pointing errors stay those of the true angles.
- *Rate sensor*: the motor tachometers read the motor rate plus a noise of one-sided
  density ``rate_noise_density`` (motor shaft rate; divided by ``gear_ratio`` in the
  wheel coordinate of the model), band-limited by a first-order sensor response of
  corner ``rate_noise_bandwidth`` (an Ornstein-Uhlenbeck process of variance
  ``density^2 pi f_b / 2``), read at the sampling instants.
- *Wind*: a torque about the azimuth axis, a first-order (Ornstein-Uhlenbeck) process
  of rms ``wind_torque_rms`` and corner ``wind_corner_frequency`` (one-sided spectrum
  ``S(f) = 2 sigma^2 / (pi f_c (1 + (f / f_c)^2))``), applied where the drives' truck
  torque is, at the wheel attachment of the structure (it drives the rigid body and
  each flexible mode as the truck torque does), in the wheel coordinate ``/
  wheel_ratio``.
- A *continuous* controller with a quantised or noisy sensor or wind is simulated as
  the same controller sampled at the simulation step, without delay: the limit that
  the sampled loop reaches as its sample rate grows (tests/models/test_servo.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from toolkit.core import checks as check
from toolkit.core.signature import keywords
from toolkit.models.margins import Margins, closure_poles

__all__ = ["Mechanics", "mechanics", "delay_samples", "zoh", "controller_matrices",
           "sampled_responses", "sampled_margins", "sampled_closed_loop", "sampled_systems",
           "uses_servo", "check_wind", "first_order_wind", "davenport_wind", "has_wind",
           "discrete_response", "SENSORS", "MECHANICS_INPUTS", "s_poles"]

#: the inputs of :func:`mechanics`: friction torque (wheel, N m), drive torque on the
#: motors (wheel coordinate, N m), the azimuth rate command (rad/s; the states are
#: relative to it), the dither (rad/s, read by the controller only: its column is zero)
#: and the wind torque about the azimuth axis (N m)
MECHANICS_INPUTS = ("friction", "drive", "rate", "dither", "wind")
#: the sensors the controller reads: encoder error (azimuth, rad, relative to the
#: command) and motor rate (wheel coordinate, rad/s)
SENSORS = ("encoder", "motor_rate")


@keywords
@dataclass(frozen=True)
class Mechanics:
    """The continuous mechanics of an axis, its sensors and its controller gains.

    Parameters
    ----------
    A, B, C, S, states, gains, wheel_ratio, sample_period, delay, closed_index
        The attributes of the same names.

    Attributes
    ----------
    A : numpy.ndarray
        State matrix of the mechanics (the model's states without the two integrals).
    B : numpy.ndarray
        Input matrix, columns :data:`MECHANICS_INPUTS`.
    C : numpy.ndarray
        The model's outputs (:data:`toolkit.models.schema.OUTPUTS`) on these states.
    S : numpy.ndarray
        Rows of the sensors :data:`SENSORS` on these states.
    states : tuple of str
        State names.
    gains : dict
        ``rate_p``, ``rate_i``, ``position_p``, ``position_i`` of the model.
    wheel_ratio : float
        Wheel rate per azimuth rate.
    sample_period : float
        ``1 / sample_rate``, s.
    delay : int
        Computation delay, samples.
    closed_index : tuple of int
        Index of each of these states in the model's closed-loop state vector.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    S: np.ndarray
    states: tuple
    gains: dict
    wheel_ratio: float
    sample_period: float
    delay: int
    closed_index: tuple


@keywords
def uses_servo(model) -> bool:
    """Whether a model's runs need the servo simulation of this module: a sampled
    controller, an encoder resolution, rate-sensor noise or wind.

    Parameters
    ----------
    model : toolkit.models.telescope.TelescopeModel
        The axis.
    """
    v = {k: p.value for k, p in model.all_params.items()}
    return (v.get("controller", "continuous") == "sampled"
            or any(v.get(k, 0.0) > 0.0 for k in ("encoder_resolution", "rate_noise_density"))
            or has_wind(v))


@keywords
def first_order_wind(v) -> bool:
    """Whether parameters ``v`` (name -> SI value) give a first-order wind torque.

    Parameters
    ----------
    v : Mapping
        Parameter values by name.
    """
    return v.get("wind_spectrum", "first-order") == "first-order" and \
        v.get("wind_torque_rms", 0.0) > 0.0


@keywords
def davenport_wind(v) -> bool:
    """Whether parameters ``v`` give Davenport's gusts.

    Parameters
    ----------
    v : Mapping
        Parameter values by name.
    """
    return v.get("wind_spectrum") == "davenport" and v.get("wind_speed", 0.0) > 0.0


@keywords
def has_wind(v) -> bool:
    """Whether parameters ``v`` give any wind (first-order, Davenport or a series).

    Parameters
    ----------
    v : Mapping
        Parameter values by name.
    """
    return first_order_wind(v) or davenport_wind(v) or bool(v.get("wind_series", ""))


@keywords
def check_wind(model) -> None:
    """Refuse a Davenport wind without the area, drag coefficient and arm it needs, and
    a disturbance series that cannot be read.

    Parameters
    ----------
    model : toolkit.models.telescope.TelescopeModel
        The axis.

    Raises
    ------
    ParameterError
        Naming the first of ``wind_area``, ``wind_drag_coefficient``, ``wind_arm`` that
        is zero, or ``wind_series``.
    """
    v = {k: p.value for k, p in model.all_params.items()}
    if v.get("wind_series", ""):
        from toolkit.models.disturbance import read_series

        read_series(v["wind_series"], key="wind_series")  # a bad file fails here
    if not davenport_wind(v):
        return
    for key in ("wind_area", "wind_drag_coefficient", "wind_arm"):
        if not v[key] > 0.0:
            raise check.ParameterError(
                key, f"{key} = {v[key]!r}: wind_spectrum = \"davenport\" at wind_speed = "
                     f"{v['wind_speed']:g} m/s needs {key} > 0")


@keywords
def delay_samples(model) -> int:
    """The computation delay of a model in samples, checked.

    Parameters
    ----------
    model : toolkit.models.telescope.TelescopeModel
        The axis.

    Returns
    -------
    int
        The delay, samples (0 for a continuous controller).

    Raises
    ------
    ParameterError
        ``computation_delay`` not a whole number of samples, or not zero with a
        continuous controller.
    """
    tau = float(model.all_params["computation_delay"].value)
    fs = model.sample_rate
    if model.all_params["controller"].value == "continuous":
        if tau != 0.0:
            raise check.ParameterError(
                "computation_delay", f"computation_delay = {tau!r} s needs controller = "
                                     f"\"sampled\"; a continuous controller takes 0 s")
        return 0
    k = tau * fs
    if abs(k - round(k)) > 1e-6:
        raise check.ParameterError(
            "computation_delay", f"computation_delay = {tau!r} s is {k:.6g} samples at "
                                 f"sample_rate = {fs:g} Hz; allowed: a whole number of "
                                 f"samples (e.g. \"1 sample\", {1.0 / fs!r} s)")
    return int(round(k))


@keywords
def mechanics(model) -> Mechanics:
    """The continuous mechanics of ``model`` with its sensors (module docstring).

    Parameters
    ----------
    model : toolkit.models.telescope.TelescopeModel
        The axis.

    Returns
    -------
    Mechanics
    """
    Am, b, c_motor, c_enc, mech = model._mechanics()
    n = model.wheel_ratio
    B_closed = model._B
    iWm = model._idx["motor_rate"]
    rate = B_closed[mech, 1].copy()
    rate[mech.index(iWm)] = 0.0  # the closed loop's feedforward through the rate PI
    wind = np.zeros(len(mech))
    Js = model.inertias["structure"]
    iWs = 7
    wind[mech.index(iWs)] = 1.0 / (n * Js)
    part = np.asarray(model.params["mode_participation"].value)
    for k, p in enumerate(part):
        wind[mech.index(9 + 2 * k)] = p / (n * Js)  # 1 / (n J_k), J_k = Js / p_k
    B = np.column_stack([B_closed[mech, 0], b, rate, np.zeros(len(mech)), wind])
    C = model._C[:, mech]
    S = np.vstack([c_enc, c_motor])
    states = tuple(model._states[i] for i in mech)
    fs = model.sample_rate
    return Mechanics(A=Am, B=B, C=C, S=S, states=states, gains=dict(model.gains),
                     wheel_ratio=n, sample_period=1.0 / fs, delay=delay_samples(model),
                     closed_index=tuple(mech))


@keywords
def zoh(A, B, T: float) -> tuple[np.ndarray, np.ndarray]:
    """The zero-order-hold discretisation ``[Ad Bd; 0 I] = expm([A B; 0 0] T)``.

    Parameters
    ----------
    A, B : array_like
        Continuous state and input matrices.
    T : float
        The period, s.

    Returns
    -------
    Ad, Bd : numpy.ndarray
    """
    A = np.asarray(A, float)
    B = np.asarray(B, float).reshape(A.shape[0], -1)
    n, m = B.shape
    M = np.zeros((n + m, n + m))
    M[:n, :n], M[:n, n:] = A * T, B * T
    E = scipy.linalg.expm(M)
    return E[:n, :n], E[:n, n:]


@keywords
def controller_matrices(mech: Mechanics, period: float) -> tuple[np.ndarray, ...]:
    """The cascade of the two PI loops as a discrete system at ``period``.

    States ``[E, Z]`` (the position and rate integrals of the model), inputs ``[e, w,
    r, d]`` (encoder error read, azimuth rad; motor rate read, wheel rad/s; rate
    command and dither, azimuth rad/s), output the drive torque (wheel N m)::

        u = r - Kp e + Kpi E;  eps = n (u + d) - w;  T = Kv eps + Kvi Z
        E+ = E - period e;  Z+ = Z + period eps

    (each integral the zero-order-hold equivalent of the continuous one).

    Parameters
    ----------
    mech : Mechanics
        The axis (its gains and wheel ratio).
    period : float
        The controller's period, s.

    Returns
    -------
    Ac, Bc, Cc, Dc : numpy.ndarray
        (2, 2), (2, 4), (2,), (4,).
    """
    g, n, T = mech.gains, mech.wheel_ratio, period
    Kv, Kvi, Kp, Kpi = g["rate_p"], g["rate_i"], g["position_p"], g["position_i"]
    eps_x = np.array([n * Kpi, 0.0])  # eps on the states
    eps_w = np.array([-n * Kp, -1.0, n, n])  # eps on the inputs
    Ac = np.array([[1.0, 0.0], [0.0, 1.0]]) + T * np.vstack([np.zeros(2), eps_x])
    Bc = T * np.vstack([[-1.0, 0.0, 0.0, 0.0], eps_w])
    Cc = Kv * eps_x + np.array([0.0, Kvi])
    Dc = Kv * eps_w
    return Ac, Bc, Cc, Dc


@keywords
def discrete_response(Ad, Bd, C, z):
    """``C (z I - Ad)^-1 Bd`` at every ``z`` (dense solves), shape (len(z), rows).

    Parameters
    ----------
    Ad : numpy.ndarray
        Discrete state matrix (n, n).
    Bd : numpy.ndarray
        Input column (n,).
    C : numpy.ndarray
        Output rows (rows, n).
    z : numpy.ndarray
        Points of the z-plane.
    """
    n = Ad.shape[0]
    M = z[:, None, None] * np.eye(n)[None] - Ad[None]
    X = np.linalg.solve(M, np.broadcast_to(Bd.reshape(n, 1), (len(z), n, 1)))
    return np.einsum("rn,fn->fr", C, X[:, :, 0])


@keywords
def sampled_responses(model, f) -> tuple[np.ndarray, np.ndarray]:
    """Open-loop responses of the sampled rate and position loops at ``f`` (Hz).

    As :meth:`toolkit.models.telescope.TelescopeModel.loop_responses`, on ``z = exp(j 2
    pi f Ts)``: ``L_rate = C_rate(z) z^-d G_motor(z)`` opened at the drive command with
    the position loop open, ``G_motor`` the zero-order-hold equivalent of the motor
    torque to the motor rate; ``L_pos = C_pos(z) wheel_ratio T(z)`` with ``T = C_rate
    z^-d G_enc / (1 + L_rate)``; ``C(z) = Kp + Ki Ts / (z - 1)``.

    Parameters
    ----------
    model : toolkit.models.telescope.TelescopeModel
        The axis (its controller need not be the sampled one).
    f : array_like
        Frequencies, Hz, > 0.

    Returns
    -------
    L_rate, L_pos : numpy.ndarray
        Complex, shaped like ``f``.
    """
    f = check.finite_array("f", f, positive_=True)
    mech = mechanics(model)
    Ts, d = mech.sample_period, mech.delay
    Ad, Bd = zoh(mech.A, mech.B[:, 1], Ts)
    z = np.exp(2j * math.pi * f.reshape(-1) * Ts)
    G = discrete_response(Ad, Bd, mech.S, z)
    G_enc, G_motor = G[:, 0], G[:, 1]
    g = mech.gains
    integ = Ts / (z - 1.0)
    C_rate = g["rate_p"] + g["rate_i"] * integ
    C_pos = g["position_p"] + g["position_i"] * integ
    delay = z ** (-d)
    L_rate = C_rate * delay * G_motor
    T = C_rate * delay * G_enc / (1.0 + L_rate)
    L_pos = C_pos * mech.wheel_ratio * T
    return L_rate.reshape(f.shape), L_pos.reshape(f.shape)


@keywords
def sampled_closed_loop(model, *, position: bool = True,
                        friction_gain: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """The friction-free sampled loop at the sampling instants.

    States ``[mechanics, E, Z, delay line]`` (the delay line holds the last ``d`` drive
    commands, newest first; the position integral ``E`` left out with
    ``position=False``, the position loop open).

    Parameters
    ----------
    model : toolkit.models.telescope.TelescopeModel
        The axis.
    position : bool
        Close the position loop too (default); False: the rate loop alone.
    friction_gain : float
        A viscous friction ``T = -friction_gain v`` (N m s/rad, continuous, on the
        friction input and the velocity the law reads) closed in the mechanics before
        they are sampled: the equivalent-gain loop of a describing function; 0 (default)
        leaves the loop friction-free.

    Returns
    -------
    A : numpy.ndarray
        The state matrix of one sample period.
    free : numpy.ndarray or None
        With ``position=False``, the common angle of the bodies (``A free = free``: no
        rate feedback holds it); None otherwise.
    """
    mech = mechanics(model)
    Ts, d = mech.sample_period, mech.delay
    Am = mech.A
    if friction_gain:
        from toolkit.models.schema import OUTPUTS

        Am = Am - friction_gain * np.outer(mech.B[:, 0], mech.C[OUTPUTS.index("velocity")])
    Ad, Bd = zoh(Am, mech.B[:, 1], Ts)
    Ac, Bc, Cc, Dc = controller_matrices(mech, Ts)
    nm = Ad.shape[0]
    # the controller's inputs on the closed-loop states: e = S[0] x, w = S[1] x
    ctrl = [0, 1] if position else [1]
    ns = nm + len(ctrl) + d
    Sx = np.zeros((4, ns))
    Sx[0, :nm], Sx[1, :nm] = mech.S[0], mech.S[1]
    if not position:
        Sx[0] = 0.0
    A = np.zeros((ns, ns))
    cmd = np.zeros(ns)  # the drive command computed at t_k
    cmd[nm:nm + len(ctrl)] = Cc[ctrl]
    cmd += Dc @ Sx
    applied = cmd if d == 0 else np.eye(ns)[nm + len(ctrl) + d - 1]
    A[:nm, :nm] = Ad
    A[:nm] += np.outer(Bd[:, 0], applied)
    ic = slice(nm, nm + len(ctrl))
    A[ic, ic] = Ac[np.ix_(ctrl, ctrl)]
    A[ic] += Bc[ctrl] @ Sx
    if d:
        A[nm + len(ctrl)] = cmd
        for j in range(1, d):
            A[nm + len(ctrl) + j, nm + len(ctrl) + j - 1] = 1.0
    free = None
    if not position:
        free = np.zeros(ns)
        idx = [mech.closed_index.index(i) for i in model._idx["angles"]]
        free[idx] = 1.0
    return A, free


@keywords
def s_poles(zpoles: np.ndarray, Ts: float) -> np.ndarray:
    """Discrete poles as their continuous equivalents ``log(z) / Ts`` (rad/s); a pole
    at z = 0 (the delay line) at -log(1e300) / Ts.

    Parameters
    ----------
    zpoles : numpy.ndarray
        Poles in the z-plane.
    Ts : float
        The sample period, s.
    """
    z = np.where(np.abs(zpoles) < 1e-300, 1e-300, zpoles).astype(complex)
    return np.log(z) / Ts


@keywords
def sampled_margins(model) -> Margins:
    """Stability verdict and margins of the sampled loops (:class:`Margins`).

    The loops are opened as in :meth:`toolkit.models.telescope.TelescopeModel.margins`;
    their responses are those of :func:`sampled_responses` up to 0.4999 times the
    sample rate, the crossovers refined by root finding (to 1e-12 in frequency). The
    poles are those of :func:`sampled_closed_loop`, as ``log(z) / Ts`` (rad/s), so that
    stability is ``Re < 0`` as for the continuous loop (``|z| < 1``).

    Parameters
    ----------
    model : toolkit.models.telescope.TelescopeModel
        The axis.

    Returns
    -------
    Margins
    """
    from toolkit.models.margins import loop_margins

    Ts = 1.0 / model.sample_rate
    A, _ = sampled_closed_loop(model)
    Ar, free = sampled_closed_loop(model, position=False)
    n_r = Ar.shape[0]
    rate_alone = closure_poles(Ar - np.eye(n_r), free=free) + 1.0
    poles = s_poles(np.linalg.eigvals(A), Ts)
    rate_poles = s_poles(rate_alone, Ts)
    f_top = min(300.0, 0.4999 * model.sample_rate)
    f = np.logspace(-3, math.log10(f_top), 6000)
    L_rate, L_pos = sampled_responses(model, f)
    m = loop_margins(f, L_rate, L_pos, poles, rate_poles)
    if m.rate_phase_margin is None:
        return m
    rate = _refined(f, L_rate, lambda x: sampled_responses(model, x)[0])
    pos = _refined(f, L_pos, lambda x: sampled_responses(model, x)[1])
    return Margins(*rate, *pos, m.min_damping, m.poles, m.stable, m.unstable_poles,
                   m.unstable_loop)


def _refined(f, H, response):
    """Gain margin, phase margin (deg) and lowest gain crossover (Hz) of a loop, its
    crossings located on the grid ``f`` and refined by Brent's method on ``log f``."""
    from scipy.optimize import brentq

    def at(x):
        return complex(response(np.array([math.exp(x)]))[0])

    mag = np.abs(H)
    cross_g = np.nonzero((mag[:-1] >= 1.0) != (mag[1:] >= 1.0))[0]
    ph = np.unwrap(np.angle(H))
    k = (ph + math.pi) / (2 * math.pi)
    cross_p = np.nonzero(np.floor(k[:-1]) != np.floor(k[1:]))[0]
    gms = []
    for i in cross_p:
        lo, hi = math.log(f[i]), math.log(f[i + 1])
        if at(lo).imag * at(hi).imag < 0:
            x = brentq(lambda y: at(y).imag, lo, hi, xtol=1e-14, rtol=1e-14)
        else:
            x = lo
        L = at(x)
        if abs(L) < 1.0 and L.real < 0:
            gms.append(1.0 / abs(L))
    gm = float(min(gms)) if gms else math.inf
    if cross_g.size == 0:
        return gm, math.inf, math.nan
    pms, fcs = [], []
    for i in cross_g:
        x = brentq(lambda y: abs(at(y)) - 1.0, math.log(f[i]), math.log(f[i + 1]),
                   xtol=1e-14, rtol=1e-14)
        L = at(x)
        pms.append(180.0 - abs(math.degrees(math.atan2(L.imag, L.real))))
        fcs.append(math.exp(x))
    return gm, float(min(pms)), float(fcs[0])


@keywords
def sampled_systems(model, *, friction_gain: float = 0.0) -> dict:
    """The sampled loop's parts as python-control discrete-time systems (``dt = Ts``).

    Parameters
    ----------
    model : toolkit.models.telescope.TelescopeModel
        The axis.
    friction_gain : float
        A viscous friction ``T = -friction_gain v`` (N m s/rad) closed in the continuous
        mechanics first (:func:`sampled_closed_loop`): with the averaged friction's
        gain, the averaged loop of a dithered axis at its sampling instants; 0 (default)
        the friction-free loop.

    Returns
    -------
    dict
        ``"mechanics"``: the zero-order-hold equivalent of the mechanics, inputs
        :data:`MECHANICS_INPUTS`, outputs the model's outputs then :data:`SENSORS`;
        ``"controller"``: the two PI loops (inputs ``encoder``, ``motor_rate``,
        ``rate``, ``dither``; output ``drive``); ``"closed_loop"``: the friction-free
        loop at the sampling instants, states as :func:`sampled_closed_loop`, outputs
        the model's outputs.
    """
    import control as ct

    from toolkit.models.schema import OUTPUTS

    mech = mechanics(model)
    Ts = mech.sample_period
    Am = mech.A
    if friction_gain:
        Am = Am - friction_gain * np.outer(mech.B[:, 0], mech.C[OUTPUTS.index("velocity")])
    Ad, Bd = zoh(Am, mech.B, Ts)
    Cm = np.vstack([mech.C, mech.S])
    plant = ct.ss(Ad, Bd, Cm, np.zeros((Cm.shape[0], Bd.shape[1])), Ts,
                  inputs=list(MECHANICS_INPUTS), outputs=[*OUTPUTS, *SENSORS],
                  states=list(mech.states), name="mechanics")
    Ac, Bc, Cc, Dc = controller_matrices(mech, Ts)
    ctrl = ct.ss(Ac, Bc, Cc.reshape(1, 2), Dc.reshape(1, 4), Ts,
                 inputs=["encoder", "motor_rate", "rate", "dither"], outputs=["drive"],
                 states=["position_integral", "rate_integral"], name="controller")
    A, _ = sampled_closed_loop(model, friction_gain=friction_gain)
    nm = Ad.shape[0]
    Cl = np.zeros((len(OUTPUTS), A.shape[0]))
    Cl[:, :nm] = mech.C
    # the exogenous inputs rate and dither at the sampling instants
    Bl = np.zeros((A.shape[0], 2))
    Bl[:nm, 0] = Bd[:, 2]
    d = mech.delay
    for j, col in enumerate((2, 3)):
        cmd = Dc[col]
        if d == 0:
            Bl[:nm, j] += Bd[:, 1] * cmd
        else:
            Bl[nm + 2, j] = cmd
        Bl[nm:nm + 2, j] += Bc[:, col]
    closed = ct.ss(A, Bl, Cl, np.zeros((len(OUTPUTS), 2)), Ts, inputs=["rate", "dither"],
                   outputs=list(OUTPUTS), name="sampled_loop")
    return {"mechanics": plant, "controller": ctrl, "closed_loop": closed}
