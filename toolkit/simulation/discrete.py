"""The plant as the simulator steps it: the exact zero-order-hold discretisation (paper
eq. 4), the checks of a loop and a step before a run, and the size of a run.

The plant convention and the step itself are described in
:mod:`toolkit.simulation.simulator`; this module holds the parts that depend only on the
plant and the step: :func:`discretize` (cached), :func:`check_loop` (an unstable loop or
a step that cannot resolve the fastest mode is refused), the chatter test of the stuck
flag (:func:`check_stick_events`), the step count of a run (:func:`n_steps_for`) and its
memory (:func:`run_memory`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg

from toolkit.core import checks as check
from toolkit.core.signature import keywords
from toolkit.linear.plant import check_plant
from toolkit.simulation.substep import substep_series

__all__ = ["DiscretePlant", "discretize", "check_loop", "unstable_mode", "refuse_unstable",
           "check_stick_events", "n_steps_for", "run_memory", "kept_samples",
           "MIN_STEPS_PER_MODE_PERIOD", "MAX_STICK_TRANSITIONS_PER_STEP"]

#: the step must give the fastest mode of the plant at least this many steps per period
MIN_STEPS_PER_MODE_PERIOD = 4
#: a stuck flag that changes at more than this fraction of the steps is chatter
MAX_STICK_TRANSITIONS_PER_STEP = 0.75


@keywords
@dataclass(frozen=True)
class DiscretePlant:
    """A plant discretised for the simulator (zero-order hold at ``dt``, eq. 4).

    Built by :func:`discretize`, not by hand.

    Parameters
    ----------
    dt, Ad, Bdf, Bde, C, De, Df, i_velocity, g, input_labels, exo_labels, output_labels
        The attributes of the same names.
    state_labels, name, kernel_arrays, eigenvalues, substep
        The attributes of the same names.

    Attributes
    ----------
    dt : float
        Step, s.
    Ad, Bdf, Bde : ndarray
        The discrete state matrix and the input columns of the friction and of the
        exogenous inputs.
    C, De, Df : ndarray
        The output matrix and the feedthrough of the exogenous inputs and of the friction.
    i_velocity : int
        Row of ``velocity`` among the outputs.
    g : float
        ``Cv Bdf``: velocity at t + dt per unit friction held over the step (> 0).
    input_labels, exo_labels, output_labels, state_labels : tuple of str
        The plant's labels (``exo_labels``: the inputs other than ``friction``).
    name : str
        The plant's name.
    kernel_arrays : tuple
        The stacked matrices of :mod:`toolkit.simulation.kernel`.
    eigenvalues : ndarray
        Eigenvalues of the continuous ``A``, rad/s.
    substep : SubstepSeries or None
        The motion inside a step (:mod:`toolkit.simulation.substep`), by which the
        simulator locates its events; None where the series does not converge.
    """

    dt: float
    Ad: np.ndarray
    Bdf: np.ndarray
    Bde: np.ndarray
    C: np.ndarray
    De: np.ndarray
    Df: np.ndarray
    i_velocity: int
    g: float
    input_labels: tuple[str, ...]
    exo_labels: tuple[str, ...]
    output_labels: tuple[str, ...]
    state_labels: tuple[str, ...]
    name: str = ""
    kernel_arrays: tuple = field(default=(), repr=False)
    eigenvalues: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    substep: object = field(default=None, repr=False)

    @property
    def nstates(self) -> int:
        """Number of states."""
        return self.Ad.shape[0]


_CACHE: dict = {}
_CACHE_SIZE = 32


@keywords
def discretize(plant, dt: float) -> DiscretePlant:
    """Check ``plant`` and discretise it exactly with a zero-order hold (paper eq. 4).

    Parameters
    ----------
    plant : control.StateSpace
        Continuous plant with an input named ``friction`` and an output named
        ``velocity`` (the convention of :mod:`toolkit.simulation.simulator`).
    dt : float
        Step, s, > 0.

    Returns
    -------
    DiscretePlant

    See Also
    --------
    check_loop : the checks of the discretised loop before a run.
    toolkit.simulation.simulator.simulate : the run.

    Notes
    -----
    ``[Ad Bd; 0 I] = expm([A B; 0 0] dt)``: exact for inputs held over the step. The last
    32 discretisations are kept, keyed by the matrices, the labels and dt, so that a sweep
    over inputs or laws on one plant pays for the matrix exponential once.
    """
    dt = check.magnitude("dt", dt, unit="s")  # a subnormal step holds no friction impulse
    pm = check_plant(plant, name="plant")
    A, B, C, D = pm.A, pm.B, pm.C, pm.D
    ins, outs, sts = pm.inputs, pm.outputs, pm.states
    jf, iv, name = pm.friction, pm.velocity, pm.name
    key = (A.tobytes(), B.tobytes(), C.tobytes(), D.tobytes(), A.shape, B.shape, C.shape,
           ins, outs, sts, name, float(dt))
    hit = _CACHE.get(key)
    if hit is not None:
        return hit
    dplant = _discretize(A, B, C, D, dt, ins, outs, sts, jf, iv, name)
    if len(_CACHE) >= _CACHE_SIZE:
        _CACHE.pop(next(iter(_CACHE)))
    _CACHE[key] = dplant
    return dplant


def _discretize(A, B, C, D, dt, ins, outs, sts, jf, iv, name) -> DiscretePlant:
    n = A.shape[0]
    m = B.shape[1]
    M = np.zeros((n + m, n + m))
    with np.errstate(all="ignore"):  # an overflow is refused below, with its reason
        M[:n, :n] = A * dt
        M[:n, n:] = B * dt
        E = scipy.linalg.expm(M) if np.all(np.isfinite(M)) else M
    if not np.all(np.isfinite(E)):
        rho = float(np.abs(np.linalg.eigvals(A)).max(initial=0.0))
        dt_max = 2 * math.pi / (MIN_STEPS_PER_MODE_PERIOD * rho) if rho else math.inf
        raise check.ParameterError(
            "dt", f"dt={dt!r} s: the zero-order hold of the plant over one step overflows "
                  f"(largest |lambda| x dt = {rho * dt:.3g}); allowed: a step that resolves "
                  f"the plant, dt <= {dt_max:.4g} s")
    Ad = E[:n, :n]
    Bd = E[:n, n:]
    exo = [k for k in range(m) if k != jf]
    Bdf = np.ascontiguousarray(Bd[:, jf])
    Bde = np.ascontiguousarray(Bd[:, exo])
    if not (np.all(np.isfinite(Ad)) and np.all(np.isfinite(Bd))):
        raise check.ParameterError(
            "dt", f"dt={dt!r} is too long for this plant: exp(A dt) overflows")
    g = float(C[iv] @ Bdf)
    if not g > 0.0:
        raise check.ParameterError(
            "plant",
            f"plant must let the friction act on the velocity within one step: Cv Bdf "
            f"(velocity at t + dt per unit friction held over dt) must be > 0, got {g!r} at "
            f"dt={dt!r}. Check that 'velocity' has relative degree one from 'friction' and "
            f"that a positive friction input accelerates positive velocity")
    De = np.ascontiguousarray(D[:, exo])
    Df = np.ascontiguousarray(D[:, jf])
    p = C.shape[0]
    R = -(-(n + 1 + p) // 4) * 4
    stacked = np.zeros((R, n + len(exo)))
    stacked[:n, :n], stacked[:n, n:] = Ad, Bde
    stacked[n, :n], stacked[n, n:] = C[iv] @ Ad, C[iv] @ Bde
    stacked[n + 1:n + 1 + p, :n], stacked[n + 1:n + 1 + p, n:] = C, De
    karr = (np.ascontiguousarray(stacked[:, :n].T), np.ascontiguousarray(stacked[:, n:].T),
            Bdf, np.ascontiguousarray(De[iv]), Df, iv)
    series = substep_series(A, B, C[iv], jf=jf, exo=exo, dt=dt)
    return DiscretePlant(dt=dt, Ad=Ad, Bdf=Bdf, Bde=Bde, C=C, De=De, Df=Df, i_velocity=iv,
                         g=g, input_labels=ins, exo_labels=tuple(ins[k] for k in exo),
                         output_labels=outs, state_labels=sts,
                         name=name, kernel_arrays=karr, eigenvalues=np.linalg.eigvals(A),
                         substep=series)



@keywords
def unstable_mode(eigenvalues) -> complex | None:
    """The eigenvalue of largest real part if it is unstable (real part > 1e-9 times the
    largest magnitude, or 1e-9 when all are smaller), else None.

    Eigenvalues on the imaginary axis (an undamped spring, the integrator of a free
    mass) count as stable: their motion stays bounded or grows only polynomially.

    Parameters
    ----------
    eigenvalues : array_like of complex
        Eigenvalues of a continuous ``A``, rad/s.

    Returns
    -------
    complex or None

    See Also
    --------
    refuse_unstable : the error naming it.
    """
    lam = np.asarray(eigenvalues, dtype=complex)
    if lam.size == 0:
        return None
    worst = lam[np.argmax(lam.real)]
    tol = 1e-9 * max(1.0, float(np.abs(lam).max()))
    return complex(worst) if worst.real > tol else None


@keywords
def check_loop(dplant: DiscretePlant, *, allow_unstable: bool = False,
               check_step: bool = True) -> None:
    """Refuse a run whose numbers cannot be right, before it starts.

    Parameters
    ----------
    dplant : DiscretePlant
        The discretised plant (its continuous eigenvalues and step).
    allow_unstable : bool
        Run a plant whose linear loop (friction removed, the matrix ``A``) has an
        eigenvalue with positive real part. Refused by default: such a run grows
        without bound, and a statistic of it says nothing about the axis.
    check_step : bool
        Refuse a step that gives the fastest mode of ``A`` (largest ``|lambda|``, rad/s)
        fewer than :data:`MIN_STEPS_PER_MODE_PERIOD` steps per period, i.e. require
        ``dt <= 2 pi / (4 |lambda|max)``. The friction law is sampled once per step
        (eq. 5-7), so a step that cannot follow the loop's fastest motion cannot place
        its stick and slip events either (the GBT-like model at 0.5 s reports 0.00007
        mdeg of stick-slip where 1 ms gives 1.42 mdeg). The zero-order hold itself is
        exact at any step; pass ``False`` for a plant whose fast modes are known to play
        no part (an overdamped sensor filter, say).

    Raises
    ------
    ParameterError
        ``parameter="plant"`` for an unstable loop (giving the eigenvalue), ``"dt"``
        for a step too long for the fastest mode (giving it and the largest step that
        passes).

    See Also
    --------
    unstable_mode, discretize
    """
    lam = dplant.eigenvalues
    if not allow_unstable:
        refuse_unstable(lam)
    if check_step and lam.size:
        rho = float(np.abs(lam).max())
        dt_max = 2.0 * math.pi / (MIN_STEPS_PER_MODE_PERIOD * rho) if rho > 0 else math.inf
        if dplant.dt > dt_max * (1.0 + 1e-12):
            raise check.ParameterError(
                "dt",
                f"dt={dplant.dt!r} s cannot resolve the plant's fastest mode, |lambda| = "
                f"{rho:.6g} rad/s ({rho / (2 * math.pi):.4g} Hz): "
                f"{2 * math.pi / (rho * dplant.dt):.3g} steps per period, at least "
                f"{MIN_STEPS_PER_MODE_PERIOD} are needed (dt <= {dt_max:.4g} s), or the "
                f"stick and slip events are misplaced")


@keywords
def run_memory(dplant: DiscretePlant, n_steps: int, *, states: bool = False,
               cases: int = 1, decimate: int = 1, stored: bool = True,
               array_inputs: int | None = None) -> int:
    """Bytes the arrays of ``cases`` runs of ``n_steps`` steps take.

    A stored trace (``stored=True``) keeps, per sample (every ``decimate``-th step),
    the inputs, outputs, friction, applied torque, stuck flag, time and, with
    ``states=True``, the states. Every run also holds its sampled inputs, n_steps + 1
    samples of each of ``array_inputs`` inputs. A window summary (``stored=False``)
    keeps nothing else.

    Parameters
    ----------
    dplant : DiscretePlant
        The discretised plant (its numbers of inputs, outputs and states).
    n_steps : int
        Steps of each run.
    states : bool
        The trace keeps the states.
    cases : int
        Runs held at once.
    decimate : int
        Steps per kept sample.
    stored : bool
        A trace is stored (False: a window summary).
    array_inputs : int, optional
        Inputs sampled into arrays (arrays and callables; constants and dithers are
        generated inside the loop); default every exogenous input, the bound for an
        unknown input mix.

    Returns
    -------
    int
        Bytes.

    See Also
    --------
    n_steps_for, kept_samples
    """
    n_exo, p, nx = len(dplant.exo_labels), len(dplant.output_labels), dplant.nstates
    arrays = n_exo if array_inputs is None else array_inputs
    per_step = 8 * n_exo + 8 * (p + 2) + 1 + 8 + (8 * nx if states else 0)
    kept = kept_samples(int(n_steps), int(decimate)) if stored else 0
    return int(cases * (per_step * kept + 8 * arrays * (n_steps + 1)))


@keywords
def refuse_unstable(eigenvalues) -> None:
    """Refuse an unstable linear loop (:func:`unstable_mode`) with a ParameterError.

    Parameters
    ----------
    eigenvalues : array_like of complex
        Eigenvalues of the continuous ``A`` (friction removed), rad/s.

    Raises
    ------
    ParameterError
        ``parameter="plant"``, giving the eigenvalue and its growth time.
    """
    worst = unstable_mode(eigenvalues)
    if worst is not None:
        raise check.ParameterError(
            "plant",
            f"plant: the linear loop (friction removed) is unstable: eigenvalue "
            f"{worst.real:.6g}{worst.imag:+.6g}j rad/s of A has a positive real part "
            f"(growth time {1.0 / worst.real:.4g} s); its simulation only grows "
            f"without bound. Stabilise the loop (every real part <= 0), or pass "
            f"allow_unstable=True to run it anyway")


@keywords
def check_stick_events(dplant: DiscretePlant, *, flips: int, n: int, where: str = "") -> None:
    """Refuse a run whose stuck flag chatters.

    A flag changing at more than :data:`MAX_STICK_TRANSITIONS_PER_STEP` of the steps
    means the step is as long as the stick and slip phases themselves, so their
    durations (and every statistic built on them) are artefacts of the step. A dither
    at the minimum of
    :data:`~toolkit.simulation.inputs.MIN_STEPS_PER_DITHER_PERIOD` steps per period,
    sticking for a step at each of its two reversals, changes the flag at half of the
    steps. Runs shorter than 16 steps pass.

    Parameters
    ----------
    dplant : DiscretePlant
        The discretised plant (its step).
    flips : int
        Changes of the stuck flag over the run, as the compiled loop counts them.
    n : int
        Steps of the run.
    where : str
        Prefix of the message (``"cases[3]: "``).

    Raises
    ------
    ParameterError
        ``parameter="dt"``.
    """
    if n < 16:
        return
    if flips > MAX_STICK_TRANSITIONS_PER_STEP * (n - 1):
        raise check.ParameterError(
            "dt",
            f"{where}dt={dplant.dt!r} s does not resolve the friction's stick events: the "
            f"wheels stick or break away at {flips} of {n - 1} steps (at most "
            f"{MAX_STICK_TRANSITIONS_PER_STEP:g} of them would pass); use a shorter step")


@keywords
def n_steps_for(duration: float, dt: float) -> int:
    """Number of steps of a run of ``duration`` at ``dt``.

    ``duration / dt``, rounded when within 1e-9 of an integer, otherwise rounded down
    (:mod:`toolkit.simulation.simulator`, "Arrays and lengths").

    Parameters
    ----------
    duration : float
        Length of the run, s, >= dt.
    dt : float
        Step, s, > 0.

    Returns
    -------
    int

    See Also
    --------
    run_memory
    """
    duration = check.positive("duration", duration)
    dt = check.positive("dt", dt)
    if duration < dt:
        raise check.ParameterError("duration", f"duration must be >= dt={dt!r}, got {duration!r}")
    r = duration / dt
    if not r < 2.0**53:  # beyond exact step counts (and an overflow of duration / dt)
        raise check.ParameterError(
            "duration", f"duration={duration!r} s at dt={dt!r} s has {r:.3g} steps, more "
                        f"than any run can hold (2**53); shorten it or lengthen dt")
    k = round(r)
    return int(k) if abs(r - k) <= 1e-9 * r else int(math.floor(r))


@keywords
def kept_samples(n: int, every: int) -> int:
    """Samples kept of ``n`` steps, one every ``every`` steps from step 0.

    Parameters
    ----------
    n : int
        Steps.
    every : int
        Steps per kept sample, >= 1.

    Returns
    -------
    int
    """
    return -(-n // every)

