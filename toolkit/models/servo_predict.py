"""The linear prediction of the random errors of an axis's servo
(:mod:`toolkit.models.servo`): the wind's and the rate noise's rms in every output,
through the friction-free loop at the controller's instants.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg

from toolkit.core import checks as check
from toolkit.core.signature import keywords
from toolkit.models.servo import (
    Mechanics,
    controller_matrices,
    davenport_wind,
    discrete_response,
    first_order_wind,
    has_wind,
    mechanics,
    zoh,
)

__all__ = ["PREDICTED", "QUANTISATION_MODELS", "predicted_rms", "loop_at",
           "quantisation_rms", "quantisation_motion", "quantisation_verdict",
           "WHITE_FROM", "WHITE_FACTOR"]

#: the quantiser's input motion (rms counts per controller sample) from which the
#: white model of the rounding is the budget's prediction (:func:`quantisation_verdict`)
WHITE_FROM = 1.0
#: the factor within which the white model's rms is the simulated part where it is the
#: prediction (measured: the simulated part 0.11 to 2.8 times the prediction, a factor
#: 9.5, in the 15 of 48 cases of the built-in model and the 34-m and 70-m example axes
#: where the input moves at least a count per reading: benchmarks/bench_budget.py)
WHITE_FACTOR = 10.0

#: the linear models of the encoder's quantisation :func:`quantisation_rms` gives
QUANTISATION_MODELS = ("white", "ramp")


#: the sources :func:`predicted_rms` predicts, each through the friction-free loop
PREDICTED = ("wind", "sensor_noise")


@keywords
def loop_at(mech: Mechanics, period: float, delay: int, wind_corner: float | None):
    """The friction-free loop at the instants ``k period``.

    Parameters
    ----------
    mech : Mechanics
        The axis's mechanics.
    period : float
        The controller's period, s.
    delay : int
        Its delay, samples.
    wind_corner : float or None
        The first-order wind's corner, Hz (None: no wind state).

    Returns
    -------
    A : numpy.ndarray
        The state matrix over one period, states ``[mechanics, wind (if any), E, Z,
        delay line]``.
    reading : numpy.ndarray
        (states, 2): how an error of the encoder reading and of the rate reading at a
        sample enters the next state.
    Q : numpy.ndarray or None
        The wind's process-noise covariance over one period, per unit variance.
    nm : int
        The number of mechanics states (the first ones).
    """
    nm = mech.A.shape[0]
    nw = 0 if wind_corner is None else 1
    F = np.zeros((nm + nw, nm + nw))
    F[:nm, :nm] = mech.A
    Qw = None
    if nw:
        wc = 2 * math.pi * wind_corner
        F[:nm, nm] = mech.B[:, 4]
        F[nm, nm] = -wc
        L = np.zeros((nm + 1, 1))
        L[nm, 0] = math.sqrt(2 * wc)  # unit variance
        n2 = 2 * (nm + 1)  # Van Loan: the noise covariance over one period
        VL = np.zeros((n2, n2))
        VL[:nm + 1, :nm + 1] = -F * period
        VL[:nm + 1, nm + 1:] = (L @ L.T) * period
        VL[nm + 1:, nm + 1:] = F.T * period
        E = scipy.linalg.expm(VL)
        Phi = E[nm + 1:, nm + 1:].T
        Qw = Phi @ E[:nm + 1, nm + 1:]
        Qw = 0.5 * (Qw + Qw.T)
    Bdrive = np.zeros((nm + nw, 1))
    Bdrive[:nm, 0] = mech.B[:, 1]
    Ad, Bd = zoh(F, Bdrive, period)
    Ac, Bc, Cc, Dc = controller_matrices(mech, period)
    nx = nm + nw
    ns = nx + 2 + delay
    Sx = np.zeros((2, ns))
    Sx[0, :nm], Sx[1, :nm] = mech.S[0], mech.S[1]
    A = np.zeros((ns, ns))
    cmd = np.zeros(ns)
    cmd[nx:nx + 2] = Cc
    cmd += Dc[:2] @ Sx
    applied = cmd if delay == 0 else np.eye(ns)[nx + 2 + delay - 1]
    A[:nx, :nx] = Ad
    A[:nx] += np.outer(Bd[:, 0], applied)
    A[nx:nx + 2, nx:nx + 2] = Ac
    A[nx:nx + 2] += Bc[:, :2] @ Sx
    if delay:
        A[nx + 2] = cmd
        for j in range(1, delay):
            A[nx + 2 + j, nx + 2 + j - 1] = 1.0
    reading = np.zeros((ns, 2))  # an error of the encoder (0) and rate (1) readings
    for c in (0, 1):
        reading[nx:nx + 2, c] = Bc[:, c]
        if delay == 0:
            reading[:nx, c] += Bd[:, 0] * Dc[c]
        else:
            reading[nx + 2, c] += Dc[c]
    Q = None
    if nw:
        Q = np.zeros((ns, ns))
        Q[:nx, :nx] = Qw
    return A, reading, Q, nm


def _wind_variance(mech: Mechanics, v: dict, period: float, delay: int) -> np.ndarray:
    """The variance of every output from the model's wind: the first-order part by the
    discrete Lyapunov equation, Davenport's and a measured series' from their spectra
    through the loop at ``period`` (the wind held over each period: exact for a
    continuous controller, run at the step; for a sampled one the wind's frequencies lie
    far below the sample rate)."""
    from toolkit.models import disturbance as dist
    from toolkit.models.schema import OUTPUTS

    var = np.zeros(len(OUTPUTS))
    if first_order_wind(v):
        A, _, Q, nm = loop_at(mech, period, delay, v["wind_corner_frequency"])
        C = np.zeros((len(OUTPUTS), A.shape[0]))
        C[:, :nm] = mech.C
        var += _output_rms(A, Q * v["wind_torque_rms"] ** 2, C) ** 2
    if not (davenport_wind(v) or v.get("wind_series", "")):
        return var
    A, _, _, nm = loop_at(mech, period, delay, None)
    bw = np.zeros(A.shape[0])
    bw[:nm] = zoh(mech.A, mech.B[:, 4], period)[1][:, 0]
    C = np.zeros((len(OUTPUTS), A.shape[0]))
    C[:, :nm] = mech.C

    def gain2(f):  # |H(f)|^2 of every output, (len(f), outputs)
        z = np.exp(2j * math.pi * f * period)
        return np.abs(discrete_response(A, bw, C, z)) ** 2

    if davenport_wind(v):
        f = np.logspace(-5, math.log10(0.45 / period), 4000)
        var += np.trapezoid(dist.gust_psd_of(v)(f)[:, None] * gain2(f), f, axis=0)
    if v.get("wind_series", ""):
        t, T = dist.read_series(v["wind_series"])
        grid = np.arange(t[0], t[-1], period)
        x = np.interp(grid, t, T)
        X = np.fft.rfft(x - x.mean())
        N = grid.size
        f = np.arange(X.size) / (N * period)
        S = 2.0 * np.abs(X) ** 2 * period / N  # one-sided periodogram
        S[0] = 0.0
        var += np.sum(S[1:, None] * gain2(f[1:]), axis=0) / (N * period)
    return var


def _output_rms(A, Q, C):
    """The stationary rms of ``C s`` for ``s+ = A s + noise`` of covariance ``Q``."""
    # balanced first (a diagonal similarity D: the states' scales, angles of 1e-9 rad
    # beside rates and integrals, span many decades), P = D P' D
    Ab, (sc, _) = scipy.linalg.matrix_balance(A, permute=False, separate=True)
    Qb = Q / np.outer(sc, sc)
    P = scipy.linalg.solve_discrete_lyapunov(Ab, Qb) * np.outer(sc, sc)
    var = np.einsum("ij,jk,ik->i", C, P, C)
    return np.sqrt(np.maximum(var, 0.0))


@keywords
def predicted_rms(model, *, dt: float | None = None) -> dict:
    """The linear prediction of the rms each random source adds to every output.

    Through the friction-free loop (the friction's torque held constant, as while the
    axis slides: the prediction holds while the wheels do not stop), at the
    controller's instants, each source independent of the others:

    - ``wind``: the first-order wind torque (module docstring), exactly discretised
      over the period (Van Loan's integral of its covariance);
    - ``sensor_noise``: the rate sensor's first-order noise, sampled as the controller
      reads it.

    The encoder's quantisation is predicted by :func:`quantisation_rms` (it needs the
    rate and, for its ramp model, the dither and the window).

    The loop is the sampled one at ``1 / sample_rate`` (with its delay) for a sampled
    controller, and for a continuous one the same controller at the simulation step
    ``dt``, as :func:`track_servo` runs it.

    Parameters
    ----------
    model : toolkit.models.telescope.TelescopeModel
        The axis.
    dt : float, optional
        The simulation step of a continuous controller's run, s (default 1 ms); for a
        sampled controller, the period is its own, ``round(1 / (sample_rate dt))``
        steps of ``dt`` when given.

    Returns
    -------
    dict
        Source (:data:`PREDICTED`, only those the model has) -> output name
        (:data:`toolkit.models.schema.OUTPUTS`) -> rms in the output's unit.
    """
    from toolkit.models.schema import OUTPUTS
    from toolkit.simulation.servo import ou_variance

    v = {k: p.value for k, p in model.all_params.items()}
    if not has_wind(v) and not v["rate_noise_density"] > 0.0:
        return {}  # no source to predict (and no servo mechanics to build for one)
    mech = mechanics(model)
    if model.controller == "sampled":
        Ts = mech.sample_period
        period = Ts if dt is None else max(1, round(Ts / dt)) * dt
        delay = mech.delay
    else:
        period, delay = (1e-3 if dt is None else check.positive("dt", dt)), 0
    out = {}
    if has_wind(v):
        out["wind"] = np.sqrt(_wind_variance(mech, v, period, delay))
    A, reading, _, nm = loop_at(mech, period, delay, None)
    C = np.zeros((len(OUTPUTS), A.shape[0]))
    C[:, :nm] = mech.C
    if v["rate_noise_density"] > 0.0:
        fb = v["rate_noise_bandwidth"]
        dens = v["rate_noise_density"] / v["gear_ratio"]
        var = ou_variance(density=dens, corner=fb)
        a = math.exp(-2 * math.pi * fb * period)
        ns = A.shape[0]
        An = np.zeros((ns + 1, ns + 1))  # the noise's own state appended
        An[:ns, :ns] = A
        An[:ns, ns] = reading[:, 1]
        An[ns, ns] = a
        Qn = np.zeros((ns + 1, ns + 1))
        Qn[ns, ns] = var * (1 - a * a)
        out["sensor_noise"] = _output_rms(An, Qn, np.hstack([C, np.zeros((len(OUTPUTS), 1))]))
    return {src: dict(zip(OUTPUTS, map(float, r), strict=True)) for src, r in out.items()}


@keywords
def quantisation_rms(model, *, rate: float, dither=None, window: tuple = (35.0, 40.0),
                     dt: float | None = None, method: str = "white") -> dict:
    """The linear prediction of the rms the encoder's quantisation adds to every output
    over ``window``, through the friction-free loop from the encoder reading to the
    outputs at the controller's instants (the loop of :func:`predicted_rms`).

    The quantisation is an additive error of the reading, ``e_q = res round((theta +
    e) / res) - (theta + e)`` (``theta`` the commanded angle, ``e`` the encoder error),
    fed through the closed loop. Two models of ``e_q``, each with its assumption:

    - ``"ramp"``: the error of rounding the
      commanded ramp plus the dither's own encoder motion, ``e_q[k] = res round(x_k /
      res) - x_k``, ``x_k = rate t_k + e_d(t_k)`` (``e_d`` the dither's linear steady
      response in the encoder error, :func:`toolkit.models.servo_response.hybrid_response` or
      the continuous loop's; zero without a dither): a sawtooth of period ``res /
      rate`` modulated by the dither, read at the samples, run through the loop from
      rest (as the simulation starts) and its rms taken over ``window``. Assumed: the
      rest of the encoder error (what the friction leaves, the quantisation's own
      feedback) is small against the resolution, so that it moves no rounding edge,
      and the loop is linear (the friction's torque as a constant: the wheels do not
      stick).
    - ``"white"`` (what the error budget reports): the classic additive model, ``e_q``
      white and uniform over one count, variance ``res^2 / 12`` at every sample,
      independent of the motion (the stationary rms, by the discrete Lyapunov
      equation). Assumed: the reading's rounding errors at successive samples are
      independent (the reading moves through many counts between samples in an
      uncorrelated way: a fast slew, or motion much larger than a count). At tracking
      rates they are not: the error is close to the sawtooth above, whose lines at
      ``rate / res`` and its harmonics the loop filters. Measured on the 70-m and 34-m
      example axes (0.3 mdeg/s, a 0.3 deg/s dither at 40 Hz, 0.01 and 0.05 arcsec,
      sampled and continuous controllers; the simulated part the difference of two
      runs with friction): the white model gave 2.0 to 28 times the simulated part in
      all eight cases, the ramp model 0.008 to 2.0 times (it misses the quantisation's
      interplay with the friction, which moves the stick and slip of the dithered
      wheel). The budget reports the white model only where
      :func:`quantisation_verdict` finds its assumption met (the input moves a count or
      more per reading, the wheels do not stick and slip), within a factor
      :data:`WHITE_FACTOR` as measured there; elsewhere it predicts none.

    Parameters
    ----------
    model : toolkit.models.telescope.TelescopeModel
        The axis (its ``encoder_resolution`` > 0; zero gives zeros).
    rate : float
        The azimuth rate command, rad/s.
    dither : toolkit.friction.dither.Dither, optional
        The dither (sine, triangle or square: its fundamental's encoder motion enters
        the ramp model; None: none).
    window : (t_start, t_end)
        The statistics window of the ramp model, s, from the start of tracking.
    dt : float, optional
        As for :func:`predicted_rms`: the step of a continuous controller's run, s
        (default 1 ms), and for a sampled one whose period is a whole number of steps.
    method : {"white", "ramp"}
        The model (default ``"white"``).

    Returns
    -------
    dict
        Output name (:data:`toolkit.models.schema.OUTPUTS`) -> rms in the output's unit.
    """
    from toolkit.models.schema import OUTPUTS

    method = check.choice("method", method, QUANTISATION_MODELS)
    rate = check.real_scalar("rate", rate)
    t0, t1 = (check.real_scalar("window", w) for w in window)
    if not 0.0 <= t0 < t1:
        raise check.ParameterError("window", f"window = {window!r}: allowed 0 <= t_start "
                                             f"< t_end, s")
    res = float(model.all_params["encoder_resolution"].value)
    if res <= 0.0:
        return dict.fromkeys(OUTPUTS, 0.0)
    mech = mechanics(model)
    if model.controller == "sampled":
        Ts = mech.sample_period
        period = Ts if dt is None else max(1, round(Ts / check.positive("dt", dt))) * dt
        delay = mech.delay
    else:
        period, delay = (1e-3 if dt is None else check.positive("dt", dt)), 0
    A, reading, _, nm = loop_at(mech, period, delay, None)
    C = np.zeros((len(OUTPUTS), A.shape[0]))
    C[:, :nm] = mech.C
    b = reading[:, 0]
    if method == "white":
        rms = _output_rms(A, np.outer(b, b) * res**2 / 12.0, C)
        return dict(zip(OUTPUTS, map(float, rms), strict=True))
    n = int(math.floor(t1 / period)) + 1
    t = np.arange(n) * period
    theta = rate * t
    if dither is not None and dither.waveform != "gaussian" and dither.amplitude > 0:
        w0 = 2 * math.pi * dither.frequency
        H = _encoder_phasor(model, w0)
        c1 = _fundamental_of(dither)
        theta = theta + np.imag(H * c1 * np.exp(1j * w0 * t))
    x = theta / res
    e = res * (np.floor(x + 0.5) - x)
    # the loop's response from rest, in balanced coordinates (the states span decades)
    Ab, (sc, _) = scipy.linalg.matrix_balance(A, permute=False, separate=True)
    bb, Cb = b / sc, C * sc[None, :]
    s = np.zeros(A.shape[0])
    first = int(math.ceil(t0 / period))
    acc = np.zeros(len(OUTPUTS))
    for k in range(n):
        if k >= first:
            y = Cb @ s
            acc += y * y
        s = Ab @ s + bb * e[k]
    rms = np.sqrt(acc / max(n - first, 1))
    return dict(zip(OUTPUTS, map(float, rms), strict=True))


def _fundamental_of(dither) -> complex:
    """The complex amplitude ``c1`` of a periodic dither's fundamental, ``Im(c1 exp(j
    w0 t))`` (sine: ``a``; square ``4 a / pi``; triangle ``8 a / pi^2`` in the waveform's
    own phase, from its series)."""
    t = np.arange(4096) / 4096.0
    x = dither(t / dither.frequency)
    return complex(2j * np.fft.rfft(x)[1] / 4096)


@keywords
def quantisation_motion(model, *, rate: float, dither=None, dt: float | None = None) -> float:
    """How far the quantiser's input moves between two readings, rms counts per
    controller sample: ``sqrt((rate T / res)^2 + (w0 A_e T / res)^2 / 2)``, the
    commanded ramp's advance and the dither's encoder motion (``A_e`` its linear
    amplitude in the encoder error, as the ramp model of :func:`quantisation_rms`
    reads it; ``w0 A_e`` its peak rate, rms ``1 / sqrt 2`` of it) over the period ``T``
    at which the encoder is read (``1 / sample_rate``, or the step ``dt`` of a
    continuous controller's run, default 1 ms).

    Parameters
    ----------
    model : toolkit.models.telescope.TelescopeModel
        The axis (its ``encoder_resolution`` > 0; zero gives inf: no rounding).
    rate : float
        The azimuth rate command, rad/s.
    dither : toolkit.friction.dither.Dither, optional
        The dither (None: none).
    dt : float, optional
        As for :func:`quantisation_rms`.

    Returns
    -------
    float
        Counts per sample, rms.
    """
    rate = check.real_scalar("rate", rate)
    res = float(model.all_params["encoder_resolution"].value)
    if res <= 0.0:
        return math.inf
    if model.controller == "sampled":
        Ts = 1.0 / model.sample_rate
        period = Ts if dt is None else max(1, round(Ts / check.positive("dt", dt))) * dt
    else:
        period = 1e-3 if dt is None else check.positive("dt", dt)
    ramp = abs(rate) * period / res
    if dither is None or dither.waveform == "gaussian" or not dither.amplitude > 0:
        return ramp
    w0 = 2 * math.pi * dither.frequency
    amp = abs(_encoder_phasor(model, w0) * _fundamental_of(dither))
    return math.sqrt(ramp**2 + 0.5 * (w0 * amp * period / res) ** 2)


@keywords
def quantisation_verdict(model, *, rate: float, dither=None, dt: float | None = None,
                         stick_slip: bool = False) -> tuple[bool, str]:
    """Whether the budget predicts the encoder's quantisation linearly, and why.

    The white model (:func:`quantisation_rms`) assumes the rounding errors of successive
    readings independent. They are when the quantiser's input moves by a count or more
    between readings (:func:`quantisation_motion` >= :data:`WHITE_FROM`); then the white
    model is the prediction, within :data:`WHITE_FACTOR` of the simulated part (measured
    0.11 to 2.8 times the prediction, 15 cases). Below it the rounding error is
    deterministic (a sawtooth of the slow ramp and the dither's small motion, the same
    at every pass of a count) and its part of the error is mostly the friction's
    reaction to it, not a linear response: the simulated part was 0.04 to 7.0 times the
    white model's value (29 cases), so it is not predicted. Nor is it where the wheels
    stick and slip (``stick_slip``): the rounding then moves the stick-slip cycle itself
    (35 and 43 times the white model on the built-in model at 0.3 mdeg/s). Measured by
    ``python -m benchmarks.run budget`` on the built-in model and the 34-m and 70-m
    example axes (sampled and continuous controllers, 0.01 and 0.05 arcsec, 0.3 and
    3 mdeg/s, with a 40 Hz dither and without).

    Parameters
    ----------
    model : toolkit.models.telescope.TelescopeModel
        The axis.
    rate : float
        The azimuth rate command, rad/s.
    dither : toolkit.friction.dither.Dither, optional
        The dither.
    dt : float, optional
        As for :func:`quantisation_rms`.
    stick_slip : bool
        The wheels stick and slip over the window (from a run, or no dither reverses
        them).

    Returns
    -------
    predicted : bool
        Whether the white model is the prediction.
    note : str
        The verdict in words, for the budget's note.
    """
    motion = quantisation_motion(model, rate=rate, dither=dither, dt=dt)
    if stick_slip:
        return False, ("not predicted linearly: the wheels stick and slip, and the "
                       "encoder's rounding moves their stick-slip cycle itself")
    if motion < WHITE_FROM:
        return False, (f"not predicted linearly: the encoder's input moves "
                       f"{motion:.3g} counts per reading (rms), under one, so its rounding "
                       f"is deterministic and its part the friction's reaction to it")
    return True, (f"the white model (the rounding uniform and independent at each reading: "
                  f"the input moves {motion:.3g} counts per reading), within a factor "
                  f"{WHITE_FACTOR:g} of the run's part on the safe side as measured")


def _encoder_phasor(model, w0: float) -> complex:
    """The linear response of the encoder error to a unit dither at ``w0`` (rad/s): the
    sampled loop's for a sampled controller, else the continuous loop's."""
    from toolkit.models.schema import OUTPUTS

    if model.controller == "sampled":
        from toolkit.models.servo_response import hybrid_response

        return complex(hybrid_response(model, [w0], input_names=["dither"],
                                       outputs=["encoder_error"])[0, 0, 0])
    from toolkit.linear.freqresp import frequency_response

    k = OUTPUTS.index("encoder_error")
    return complex(frequency_response(model._A, model._B[:, 2:3], model._C[k:k + 1],
                                      [w0])[0, 0, 0])
