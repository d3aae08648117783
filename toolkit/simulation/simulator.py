"""Reference nonlinear simulator: any continuous plant with the raw friction law.

The simulator integrates the paper's dry-friction law (eq. 1a-1b) exactly as a
discrete law held over each step, on a plant discretised exactly with a zero-order hold
(eq. 4), with the stick computation of eq. 5-7. It never uses a smooth image or a
describing function, so it can validate them.

The plant
---------
A continuous ``control.StateSpace`` with named signals (docs/conventions.md): one input
named ``friction`` (the torque or force T the law produces), one output named
``velocity`` (the rate v the law reads), any other inputs exogenous (rate command,
dither, set-point, ...) and any other outputs reported. Feedthrough from exogenous inputs
to ``velocity`` is allowed (dither added at the law's input); feedthrough from
``friction`` to ``velocity`` is rejected, and the friction must reach the velocity
within one step, in the sense of positive velocity (``g = Cv Bdf > 0``), or the stick
torque of eq. 6 does not exist. With relative degree one (the friction acts on the
inertia whose rate is read, the physical case) g is about dt / J; with a higher
relative degree r it is O(dt^r), the stick torque O(1 / dt^(r-1)), and the law sticks
only where the velocity's derivatives vanish too (the relay test uses r = 3). With feedthrough,
``velocity`` is what the law reads (for the paper's eq. 11, the wheel rate plus the
dither), and a stuck step holds that sum at zero.

The step
--------
With x_i the state at t_i = i dt, u_i the exogenous inputs and T_i the friction held
over [t_i, t_i + dt)::

    x_{i+1} = Ad x_i + Bde u_i + Bdf T_i                       (eq. 4a, zero-order hold)
    v_i     = Cv x_i + Dve u_i                                 (eq. 4b with feedthrough)
    v0      = Cv (Ad x_i + Bde u_i) + Dve u_{i+1}   velocity at t_{i+1} if T_i = 0
    g       = Cv Bdf                                 velocity at t_{i+1} per unit T_i
    Td_i    = v0 / g                                 applied torque (eq. 7)

and v_{i+1} = v0 + g T_i (eq. 5). The law then decides T_i:

1. Sliding: ``|v_i| > vc`` and Coulomb friction ``-Tc sgn(v_i)`` held over the step
   leaves the velocity with the same sign: ``T_i = -Tc sgn(v_i)``.
2. Otherwise the velocity is at zero: it is in the band ``|v_i| <= vc`` (the paper's
   numerical zero), or the sliding motion would reach or cross zero within the step
   (it has passed through the band and is never allowed to jump over it). Then
   (eq. 1a, 6-7):

   - stuck if ``|Td_i| <= Ts``: ``T_i = -Td_i``, and v_{i+1} is set to exactly 0;
   - otherwise breakaway: ``T_i = -Tb sgn(Td_i)``, where ``Tb = Tc`` by default
     (``breakaway="coulomb"``) or ``Tb = Ts`` (``breakaway="stiction"``, eq. 1a read
     literally: ``-min(|Td|, Ts) sgn(Td)`` in the band).

This is the same test whether the motion starts from rest (breakaway) or arrives at
zero while sliding and the applied torque exceeds the stiction (reversal: the motion
turns round within the step and the friction already opposes the new direction).

Why ``Tb = Tc`` by default: eq. 1a keeps the friction at Ts for as long as the velocity
stays inside the band after breakaway, so the impulse lost to the band, and with it the
result, grows like the square root of vc (the time a slowly loaded axis needs to
accelerate through the band). In continuous time the band has zero width and the
friction falls to Tc the instant motion starts; with ``Tb = Tc`` the results do not
depend on vc once it is below the velocity reached in one step (tests/test_simulate.py
shows it to 1e-12). With ``Tc = Ts`` the two choices coincide.

Consequences that the tests check: ``|T_i| <= Ts``; a stuck step gives v_{i+1} = 0
exactly; ``T_i v_{i+1} <= 0`` at every step (the friction impulse opposes the motion it
leaves, as in an implicit time-stepping scheme); ``T_i v_i <= 0`` at every step with
``|v_i| > vc`` and no zero crossing in it; the friction does no net positive work. The
step is first-order accurate at the stick-slip events (their instants are resolved to
one step) and exact between them.

Arrays and lengths
------------------
``n_steps = duration / dt`` (rounded when within 1e-9 of an integer, otherwise rounded
down). The result holds samples at t_0 .. t_{n_steps - 1}; T_i is the friction held over
[t_i, t_{i+1}). An input array may have length ``n_steps`` (its last value is held for
the one-step look-ahead of the stick prediction) or ``n_steps + 1`` (values at t_0 ..
t_{n_steps}).

Batch runs
----------
:func:`simulate_batch` runs many cases (each a dict with optional keys ``"friction"``,
``"inputs"`` and ``"x0"``) on one plant, discretised once, on ``workers`` threads (the
compiled loop releases the GIL). It returns a list of :class:`SimulationResult`, or,
with ``summary=(t_start, t_end)``, a compact :class:`BatchSummary` of window statistics
computed inside the loop without storing any time series.

References
----------
.. [1] W. Gawronski and B. Parvin, "Radiotelescope low rate tracking using dither",
   JPL / AIAA 1997: eq. 1a-1b (law), eq. 4 (discrete plant), eq. 5-7 (stick torque).
.. [2] D. Karnopp, "Computer simulation of stick-slip friction in mechanical dynamic
   systems", ASME J. Dyn. Syst. Meas. Control 107, 1985 (the zero-velocity band).

Notes
-----
Paper errata applied: the band test of eq. 5-7, printed ``|v(i+1)| <= v``, is
``<= vc``; eq. 6 divides by the scalar ``Cd Bdf``. The paper's eq. 5-7 have no
exogenous feedthrough; here the look-ahead uses ``u_{i+1}`` in the feedthrough term, so
that a dither added at the law's input is seen at the instant the velocity is tested.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg

from toolkit.core import checks as check
from toolkit.core import summary as _summary
from toolkit.core.units import counted
from toolkit.errors import DivergenceError  # noqa: F401 (re-exported)
from toolkit.friction.dither import Dither
from toolkit.friction.karnopp import Karnopp
from toolkit.linear.plant import FRICTION, VELOCITY, check_plant

MIN_STEPS_PER_DITHER_PERIOD = 8
BREAKAWAY = ("coulomb", "stiction")
_EXTRA_SIGNALS = ("friction", "applied")
RECORDS = ("trace", "window")


# --------------------------------------------------------------------------- plant


@dataclass(frozen=True)
class DiscretePlant:
    """A plant discretised for the simulator (zero-order hold at ``dt``, eq. 4)."""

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

    @property
    def nstates(self) -> int:
        return self.Ad.shape[0]


_CACHE: dict = {}
_CACHE_SIZE = 32


def discretize(plant, dt: float) -> DiscretePlant:
    """Check ``plant`` and discretise it exactly with a zero-order hold (paper eq. 4).

    Parameters
    ----------
    plant : control.StateSpace
        Continuous plant with an input named ``friction`` and an output named
        ``velocity`` (see the module docstring).
    dt : float
        Step, s, > 0.

    Returns
    -------
    DiscretePlant

    Notes
    -----
    ``[Ad Bd; 0 I] = expm([A B; 0 0] dt)``: exact for inputs held over the step. The last
    32 discretisations are kept, keyed by the matrices, the labels and dt, so that a sweep
    over inputs or laws on one plant pays for the matrix exponential once.
    """
    dt = check.positive("dt", dt)
    pm = check_plant(plant, "plant")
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
    return DiscretePlant(dt=dt, Ad=Ad, Bdf=Bdf, Bde=Bde, C=C, De=De, Df=Df, i_velocity=iv,
                         g=g, input_labels=ins, exo_labels=tuple(ins[k] for k in exo),
                         output_labels=outs, state_labels=sts,
                         name=name, kernel_arrays=karr, eigenvalues=np.linalg.eigvals(A))


#: the step must give the fastest mode of the plant at least this many steps per period
MIN_STEPS_PER_MODE_PERIOD = 4
#: a stuck flag that changes at more than this fraction of the steps is chatter
MAX_STICK_TRANSITIONS_PER_STEP = 0.75


def unstable_mode(eigenvalues) -> complex | None:
    """The eigenvalue of largest real part if it is unstable (real part > 1e-9 times the
    largest magnitude, or 1e-9 when all are smaller), else None. Eigenvalues on the
    imaginary axis (an undamped spring, the integrator of a free mass) count as
    stable: their motion stays bounded or grows only polynomially."""
    lam = np.asarray(eigenvalues, dtype=complex)
    if lam.size == 0:
        return None
    worst = lam[np.argmax(lam.real)]
    tol = 1e-9 * max(1.0, float(np.abs(lam).max()))
    return complex(worst) if worst.real > tol else None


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
    """
    lam = dplant.eigenvalues
    if not allow_unstable:
        _refuse_unstable(lam)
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


def run_memory(dplant: DiscretePlant, n_steps: int, states: bool = False,
               cases: int = 1, *, decimate: int = 1, stored: bool = True,
               array_inputs: int | None = None) -> int:
    """Bytes the arrays of ``cases`` runs of ``n_steps`` steps take.

    A stored trace (``stored=True``) keeps, per sample (every ``decimate``-th step),
    the inputs, outputs, friction, applied torque, stuck flag, time and, with
    ``states=True``, the states. Every run also holds its sampled inputs, n_steps + 1
    samples of each of ``array_inputs`` inputs (arrays and callables; constants and
    dithers are generated inside the loop; default: every exogenous input, the bound
    for an unknown input mix). A window summary (``stored=False``) keeps nothing else.
    """
    n_exo, p, nx = len(dplant.exo_labels), len(dplant.output_labels), dplant.nstates
    arrays = n_exo if array_inputs is None else array_inputs
    per_step = 8 * n_exo + 8 * (p + 2) + 1 + 8 + (8 * nx if states else 0)
    kept = _kept(int(n_steps), int(decimate)) if stored else 0
    return int(cases * (per_step * kept + 8 * arrays * (n_steps + 1)))


def _refuse_unstable(eigenvalues) -> None:
    worst = unstable_mode(eigenvalues)
    if worst is not None:
        raise check.ParameterError(
            "plant",
            f"plant: the linear loop (friction removed) is unstable: eigenvalue "
            f"{worst.real:.6g}{worst.imag:+.6g}j rad/s of A has a positive real part "
            f"(growth time {1.0 / worst.real:.4g} s); its simulation only grows "
            f"without bound. Stabilise the loop (every real part <= 0), or pass "
            f"allow_unstable=True to run it anyway")


def _check_stick_events(dplant: DiscretePlant, flips: int, n: int, where: str = "") -> None:
    """Refuse a run whose stuck flag chatters: changing (``flips`` times over its ``n``
    steps, counted by the compiled loop) at more than
    :data:`MAX_STICK_TRANSITIONS_PER_STEP` of its steps means the step is as long as the
    stick and slip phases themselves, so their durations (and every statistic built
    on them) are artefacts of the step. A dither at the minimum of
    :data:`MIN_STEPS_PER_DITHER_PERIOD` steps per period, sticking for a step at each of
    its two reversals, changes the flag at half of the steps."""
    if n < 16:
        return
    if flips > MAX_STICK_TRANSITIONS_PER_STEP * (n - 1):
        raise check.ParameterError(
            "dt",
            f"{where}dt={dplant.dt!r} s does not resolve the friction's stick events: the "
            f"wheels stick or break away at {flips} of {n - 1} steps (at most "
            f"{MAX_STICK_TRANSITIONS_PER_STEP:g} of them would pass); use a shorter step")


# --------------------------------------------------------------------------- inputs


def n_steps_for(duration: float, dt: float) -> int:
    """Number of steps of a run of ``duration`` at ``dt`` (see the module docstring)."""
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


def _dither_check(name: str, d: Dither, dt: float) -> None:
    if d.period / dt < MIN_STEPS_PER_DITHER_PERIOD:
        raise check.ParameterError(
            f"inputs[{name!r}]",
            f"inputs[{name!r}]: a dither of frequency {d.frequency!r} Hz has "
            f"{d.period / dt:.3g} steps per period at dt={dt!r}; at least "
            f"{MIN_STEPS_PER_DITHER_PERIOD} are needed (dt <= {d.period / 8:.3g} s)")


@dataclass(frozen=True)
class InputProgram:
    """The exogenous inputs of a run as the compiled loop generates them, step by step.

    Constants and :class:`~toolkit.friction.dither.Dither` signals are evaluated inside the loop
    from their parameters (nothing of the length of the run is stored); arrays and
    other callables are sampled up front into ``U``, one row each. Built and validated
    by :func:`input_program`; the fields are those of the input program of
    :mod:`toolkit.simulation.kernel`.

    Attributes
    ----------
    kinds : ndarray of int64
        (m,) what each exogenous input is.
    par : ndarray
        (m, 8) its parameters.
    U : ndarray
        Samples of the array and callable inputs, one row each.
    G : ndarray
        Sample sequences of the Gaussian dithers, one row each.
    dt : float
        Step of the loop, s (t_i = i dt).
    """

    kinds: np.ndarray
    par: np.ndarray
    U: np.ndarray
    G: np.ndarray
    dt: float

    def peak(self) -> float | None:
        """The largest input magnitude of the run (None without inputs)."""
        from toolkit.simulation import kernel as K

        peaks = []
        for j, kind in enumerate(self.kinds):
            row = int(self.par[j, 6])
            if kind == K.IN_ARRAY:
                peaks.append(float(np.abs(self.U[row]).max()))
            elif kind == K.IN_GAUSSIAN:
                peaks.append(abs(self.par[j, 0]) * float(np.abs(self.G[row]).max()))
            else:
                peaks.append(abs(float(self.par[j, 0])))
        return max(peaks) if peaks else None

    def samples(self, first: int, count: int) -> np.ndarray:
        """The inputs at steps ``first`` .. ``first + count - 1`` as an (m, count) array."""
        from toolkit.simulation import kernel as _kernel

        out = np.empty((self.kinds.size, count))
        _kernel.input_table(self.kinds, self.par, self.U, self.G, self.dt, first, out)
        return out


def _generated(spec) -> bool:
    """Whether an input spec is generated inside the loop (a number or a Dither)."""
    return type(spec) is Dither or (
        isinstance(spec, int | float | np.integer | np.floating) and not isinstance(spec, bool))


def _array_inputs(inputs) -> int:
    """How many of ``inputs`` are sampled into arrays (callables and arrays)."""
    if not isinstance(inputs, Mapping):
        return 0
    return sum(not _generated(spec) for spec in inputs.values())


def input_program(dplant: DiscretePlant, inputs: Mapping | None, n: int, *,
                  substeps: int = 1, dt: float | None = None) -> InputProgram:
    """Validate ``inputs`` of a run of ``n`` steps of ``dplant`` and build its program.

    Parameters
    ----------
    dplant : DiscretePlant
        The plant at the reporting step (labels, and the step the dither is checked at).
    inputs : dict or None
        As for :func:`simulate`.
    n : int
        Reported steps.
    substeps : int
        Loop steps per reported step (the Stribeck and LuGre laws' sub-steps): the loop
        runs ``n * substeps`` steps of ``dt``; a callable is evaluated at those steps, an
        array is held over each reported step.
    dt : float, optional
        The loop's step, s (default ``dplant.dt``; with ``substeps``, the discretised
        sub-step ``dplant.dt / substeps``).

    Returns
    -------
    InputProgram
    """
    from toolkit.simulation import kernel as K  # numba: imported when a run is about to start

    m = len(dplant.exo_labels)
    dt = dplant.dt if dt is None else dt
    nf = n * substeps
    kinds = np.full(m, K.IN_CONSTANT, dtype=np.int64)
    par = np.zeros((m, K.NPAR))
    wave_kinds = {"sine": K.IN_SINE, "triangle": K.IN_TRIANGLE, "square": K.IN_SQUARE,
                  "gaussian": K.IN_GAUSSIAN}
    rows: list[np.ndarray] = []
    gauss: list[np.ndarray] = []
    if inputs is not None and not isinstance(inputs, Mapping):
        raise check.ParameterTypeError(
            "inputs", f"inputs must be a mapping of input name to value, got "
                      f"{type(inputs).__name__}")
    for name, spec in (inputs or {}).items():
        if name not in dplant.exo_labels:
            what = ("the friction input is produced by the law, not given"
                    if name == FRICTION else f"allowed: {list(dplant.exo_labels)!r}")
            raise check.ParameterError(
                "inputs", f"inputs has an unknown input name {name!r}; {what}")
        j = dplant.exo_labels.index(name)
        if type(spec) is Dither:
            _dither_check(name, spec, dplant.dt)
            kinds[j] = wave_kinds[spec.waveform]
            par[j, :6] = (spec.amplitude, 2.0 * math.pi * spec.frequency, spec.frequency,
                          spec.phase / (2.0 * math.pi), spec.phase, spec.ramp)
            if spec.waveform == "gaussian":
                kmax = max(0, math.floor(spec.frequency * (nf * dt) + par[j, 3])) + 2
                par[j, 6] = len(gauss)
                gauss.append(spec._gaussian_samples(kmax)[:kmax + 1])
            continue
        if _generated(spec):
            value = float(spec)
            if not math.isfinite(value):
                raise check.ParameterError(
                    f"inputs[{name!r}]", f"inputs[{name!r}] must be finite, got {value!r}")
            par[j, 0] = value
            continue
        if isinstance(spec, Dither) or callable(spec):
            if isinstance(spec, Dither):
                _dither_check(name, spec, dplant.dt)
            tt = np.arange(nf + 1) * dt
            try:
                col = np.asarray(spec(tt), dtype=float)
            except (TypeError, ValueError) as exc:
                raise check.ParameterError(
                    f"inputs[{name!r}]", f"inputs[{name!r}]: the callable must take an array of "
                                         f"times and return numbers: {exc}") from None
            if col.ndim == 0:
                col = np.full(nf + 1, float(col))
            if col.shape != (nf + 1,):
                raise check.ParameterError(
                    f"inputs[{name!r}]",
                    f"inputs[{name!r}]: the callable returned shape {col.shape} "
                    f"for {nf + 1} times; a vectorised callable of t is needed")
            hold = 1
        else:
            try:
                col = np.asarray(spec, dtype=float)
            except (TypeError, ValueError):
                raise check.ParameterError(
                    f"inputs[{name!r}]", f"inputs[{name!r}] must be a number, an array, a callable "
                                         f"of t or a Dither, got {type(spec).__name__}") from None
            if col.ndim != 1 or col.shape[0] not in (n, n + 1):
                raise check.ParameterError(
                    f"inputs[{name!r}]", f"inputs[{name!r}] has shape {col.shape}; an array input "
                                         f"must have length n_steps={n} or n_steps + 1={n + 1}")
            if col.shape[0] == n:
                col = np.append(col, col[-1])
            hold = substeps
        if not np.all(np.isfinite(col)):
            raise check.ParameterError(
                f"inputs[{name!r}]", f"inputs[{name!r}] must be finite, got values containing NaN "
                                     f"or inf")
        kinds[j] = K.IN_ARRAY
        par[j, 6], par[j, 7] = len(rows), hold
        rows.append(col)
    U = np.zeros((0, 1))
    if rows:
        U = np.zeros((len(rows), max(r.size for r in rows)))
        for r, col in enumerate(rows):
            U[r, :col.size] = col
    G = np.zeros((0, 1))
    if gauss:
        G = np.zeros((len(gauss), max(g.size for g in gauss)))
        for r, z in enumerate(gauss):
            G[r, :z.size] = z
    return InputProgram(kinds=kinds, par=par, U=U, G=G, dt=float(dt))


def input_samples(dplant: DiscretePlant, inputs: Mapping | None, n: int) -> np.ndarray:
    """Exogenous input samples at t_0 .. t_n as an (m, n + 1) array (validated): the
    values the compiled loop generates (:func:`input_program`)."""
    return input_program(dplant, inputs, n).samples(0, n + 1)


def _initial_state(dplant: DiscretePlant, x0) -> np.ndarray:
    n = dplant.nstates
    if x0 is None:
        return np.zeros(n)
    x = check.finite_array("x0", x0)
    if x.shape != (n,):
        raise check.ParameterError(
            "x0", f"x0 must have shape ({n},) (the plant's states), got shape {x.shape}")
    return np.ascontiguousarray(x)


def _is_other_law(friction) -> bool:
    from toolkit.friction.laws import LuGre, Stribeck

    return isinstance(friction, Stribeck | LuGre)


def _law_array(friction, breakaway: str) -> np.ndarray:
    if not isinstance(friction, Karnopp):
        raise check.ParameterTypeError(
            "friction", f"friction must be a toolkit.friction.karnopp.Karnopp law (or, in simulate "
                        f"and in simulate_batch with summary=, a toolkit.friction.laws.Stribeck or "
                        f"LuGre law), got {type(friction).__name__}")
    check.choice("breakaway", breakaway, BREAKAWAY)
    Tb = friction.Tc if breakaway == "coulomb" else friction.Ts
    return np.array([friction.Tc, friction.Ts, friction.vc, Tb])


# --------------------------------------------------------------------------- results


def _window(t: np.ndarray, dt: float, t_start, t_end) -> slice:
    lo = 0 if t_start is None else int(np.searchsorted(
        t, check.real_scalar("t_start", t_start) - 1e-9 * dt, "left"))
    hi = t.size if t_end is None else int(np.searchsorted(
        t, check.real_scalar("t_end", t_end) - 1e-9 * dt, "left"))
    if hi <= lo:
        raise check.ParameterError(
            "window", f"the window [t_start={t_start!r}, t_end={t_end!r}) holds no samples "
                      f"of the run (t = {t[0]:g} .. {t[-1]:g} s)")
    return slice(lo, hi)


def _first_step_at(v: float, n: int, dt: float) -> int:
    """The first i in 0 .. n with ``i * dt >= v`` (n if none): ``searchsorted(t, v)``
    on t = arange(n) * dt, without the array."""
    i = min(n, max(0, math.ceil(v / dt))) if math.isfinite(v / dt) else (n if v > 0 else 0)
    while i > 0 and (i - 1) * dt >= v:
        i -= 1
    while i < n and i * dt < v:
        i += 1
    return i


def _window_steps(n: int, dt: float, t_start, t_end) -> slice:
    """:func:`_window` of a run of ``n`` steps of ``dt`` (the same steps, bitwise, as
    ``_window(arange(n) * dt, ...)``), without building its time axis."""
    lo = 0 if t_start is None else _first_step_at(
        check.real_scalar("t_start", t_start) - 1e-9 * dt, n, dt)
    hi = n if t_end is None else _first_step_at(
        check.real_scalar("t_end", t_end) - 1e-9 * dt, n, dt)
    if hi <= lo:
        raise check.ParameterError(
            "window", f"the window [t_start={t_start!r}, t_end={t_end!r}) holds no samples "
                      f"of the run (t = {0.0:g} .. {(n - 1) * dt:g} s)")
    return slice(lo, hi)


def _window_arg(window) -> tuple:
    if window is None:
        return (None, None)
    if not isinstance(window, tuple | list) or len(window) != 2:
        raise check.ParameterError(
            "window", f"window must be None or a (t_start, t_end) pair, got {window!r}")
    return tuple(window)


@dataclass(repr=False)
class SimulationResult(_summary.Summary):
    """One run of :func:`simulate`. Arrays have one entry per kept sample: every step
    (t_i = i dt), or every ``decimate``-th step (t = 0, decimate dt, ...).

    Attributes
    ----------
    t : ndarray
        Sample times, s.
    outputs : dict of str to ndarray
        Every named plant output (``velocity`` is the law's exact velocity, 0 exactly
        after a stuck step).
    velocity : ndarray
        The rate the law reads, v_i (unit of the plant's ``velocity`` output).
    friction : ndarray
        Friction torque T_i held over [t_i, t_i + dt) (N m, or the plant's unit).
    applied : ndarray
        Applied torque Td_i of eq. 7: the torque the friction must balance to give
        v_{i+1} = 0. It includes the momentum term (about J v_i / dt); it is the
        physical applied torque only while the velocity is zero.
    stuck : ndarray of bool
        The law took its stick branch over [t_i, t_i + dt): v_{i+1} = 0 exactly.
    states : ndarray or None
        States x_i, shape (n_steps, n_states), when asked for.
    dt : float
        Step of the simulation, s (the samples are ``decimate * dt`` apart).
    inputs : dict of str to ndarray
        The exogenous input samples used (zero where not given).
    law : Karnopp
        The friction law.
    state_labels, input_labels : tuple of str
        The plant's labels (for :meth:`to_timeresponse`).
    decimate : int
        Steps per kept sample (1: every step). The kept samples are bitwise those of
        the full trace at steps 0, decimate, 2 decimate, ...; statistics of a
        decimated result (:meth:`stuck_fraction`, :meth:`max_abs`) read only them.
    """

    t: np.ndarray
    outputs: dict
    velocity: np.ndarray
    friction: np.ndarray
    applied: np.ndarray
    stuck: np.ndarray
    states: np.ndarray | None
    dt: float
    inputs: dict
    law: Karnopp | None = None
    state_labels: tuple = ()
    input_labels: tuple = ()
    name: str = ""
    decimate: int = 1

    def __getitem__(self, name: str) -> np.ndarray:
        return self.signal(name)

    def _summary(self):
        n = int(self.t.size)
        duration = float(self.t[-1] - self.t[0]) if n else 0.0
        kept = [("steps", n, "")] if self.decimate == 1 else [  # one sample every decimate
            ("samples", n, ""), ("decimation", f"1 sample per {self.decimate} steps", "")]
        rows = [("duration", duration, "s"), ("step", self.dt, "ms"), *kept,
                ("law", type(self.law).__name__ if self.law is not None else None, ""),
                ("stuck fraction", float(np.mean(self.stuck)) if n else None, "%"),
                ("max |friction|", float(np.abs(self.friction).max()) if n else None,
                 _summary.PLANT_UNITS),
                ("outputs", tuple(self.outputs), "")]
        rows += [(f"p-p {nm}", float(np.ptp(y)) if n else None, _summary.signal_unit(nm))
                 for nm, y in list(self.outputs.items())[:4]]
        name = _summary.display_name(self.name)
        return f"{type(self).__name__}: {duration:.4g} s{f' of {name}' if name else ''}", rows

    def signal(self, name: str) -> np.ndarray:
        """An output by name, or ``"friction"`` / ``"applied"``."""
        if name in self.outputs:
            return self.outputs[name]
        if name == "friction":
            return self.friction
        if name == "applied":
            return self.applied
        raise KeyError(f"no signal named {name!r}; outputs are {list(self.outputs)!r}, "
                       f"plus 'friction' and 'applied'")

    def _sig(self, name: str, t_start, t_end) -> np.ndarray:
        try:
            x = self.signal(name)
        except KeyError as exc:
            raise check.ParameterError(
                "name", str(exc.args[0])) from None
        return x[_window(self.t, self.dt, t_start, t_end)]

    def peak_to_peak(self, name: str, t_start=None, t_end=None) -> float:
        """max - min of a signal over samples with t_start <= t < t_end."""
        x = self._sig(name, t_start, t_end)
        return float(x.max() - x.min())

    def max_abs(self, name: str, t_start=None, t_end=None) -> float:
        """max ``|x|`` of a signal over samples with t_start <= t < t_end."""
        return float(np.abs(self._sig(name, t_start, t_end)).max())

    def stuck_fraction(self, t_start=None, t_end=None) -> float:
        """Fraction of the (kept) steps in [t_start, t_end) that the law spent stuck."""
        return float(self.stuck[_window(self.t, self.dt, t_start, t_end)].mean())

    def plot(self, names: Sequence[str] | None = None, *, scale: Mapping | None = None,
             ax=None):
        """Plot signals against time, one axes each; returns a ``matplotlib.figure.Figure``.

        Parameters
        ----------
        names : list of str, optional
            Signals to plot, one axis each; default every output plus ``friction``.
        scale : dict of str to (factor, unit), optional
            Display scaling, e.g. ``{"velocity": (1 / MDEG, "mdeg/s")}``. Without it the
            telescope model's angles are drawn in mdeg and its rates in mdeg/s, and the
            convention's ``velocity`` and ``friction`` in the plant's own units.
        ax : matplotlib Axes or sequence of them, optional
            Draw there (one per name) instead of on a new figure.
        """
        from toolkit.plotting import figures

        names = list(self.outputs) + ["friction"] if names is None else list(names)
        for nm in names:
            self._sig(nm, None, None)  # ValueError naming an unknown signal
        scale = dict(scale or {})
        fig, axes = figures.result_axes(ax, len(names), height=1.6)
        for a, nm in zip(axes, names, strict=True):
            if nm in scale:
                f, unit = scale[nm]
            else:
                size, unit = figures.signal_scale(nm)
                f = 1.0 / size
            figures._trace(a, self.t, self.signal(nm) * f, lw=0.8)
            a.set_ylabel(f"{nm.replace('_', ' ')}\n[{unit}]")
        axes[-1].set_xlabel("time [s]")
        n = self.t.size
        name = _summary.display_name(self.name)
        law = "" if self.law is None else f", {type(self.law).__name__} friction"
        return figures.titled(fig, f"Simulation{f' of {name}' if name else ''}: "
                                   f"{self.t[-1] - self.t[0] if n else 0:.4g} s at a "
                                   f"{self.dt * 1e3:.4g} ms step{law}", ax)

    def to_timeresponse(self):
        """The run as a ``control.TimeResponseData`` (inputs include ``friction``)."""
        import control as ct

        in_labels = list(self.input_labels) or [FRICTION, *self.inputs]
        u = np.vstack([self.friction if nm == FRICTION else self.inputs[nm]
                       for nm in in_labels])
        y = np.vstack([self.outputs[nm] for nm in self.outputs])
        x = None if self.states is None else self.states.T
        return ct.TimeResponseData(
            self.t, y, x, u, output_labels=list(self.outputs),
            state_labels=list(self.state_labels) if x is not None else None,
            input_labels=in_labels, sysname=self.name or None,
            title="Reference simulation with dry friction")


@dataclass(repr=False)
class _WindowStatistics(_summary.Summary):
    """What :class:`WindowSummary` (one run) and :class:`BatchSummary` (one entry per
    case) share: the fields of the window statistics and their derived figures.

    Attributes
    ----------
    names : tuple of str
        Signals summarised: the plant outputs, then ``friction`` and ``applied``.
    minimum, maximum : dict of str to float or ndarray
        Extremes of each signal over the window (the plant's units).
    stuck_fraction : float or ndarray
        Fraction of the window's steps spent stuck.
    longest_stuck : float or ndarray
        Longest run of consecutive stuck steps in the window, s.
    t_start, t_end : float
        The window actually used, [t_start, t_end) in s.
    """

    names: tuple
    minimum: dict
    maximum: dict
    stuck_fraction: float | np.ndarray
    longest_stuck: float | np.ndarray
    t_start: float
    t_end: float

    @staticmethod
    def _value(x):
        return x

    def _check(self, name: str) -> None:
        if name not in self.minimum:
            raise check.ParameterError(
                "name", f"name={name!r} is not a signal of the summary; allowed: "
                        f"{list(self.names)!r}")

    def peak_to_peak(self, name: str):
        """max - min of a signal over the window."""
        self._check(name)
        return self._value(self.maximum[name] - self.minimum[name])

    def max_abs(self, name: str):
        """max ``|x|`` of a signal over the window."""
        self._check(name)
        return self._value(np.maximum(np.abs(self.minimum[name]), np.abs(self.maximum[name])))

    def _rows(self, first: list, middle: list) -> list:
        rows = [*first, ("window start", self.t_start, "s"), ("window end", self.t_end, "s"),
                *middle, ("stuck fraction", self.stuck_fraction, "%"),
                ("longest stuck", self.longest_stuck, "s"), ("signals", tuple(self.names), "")]
        return rows + [(f"p-p {nm}", self.peak_to_peak(nm), _summary.signal_unit(nm))
                       for nm in list(self.names)[:4]]


@dataclass(repr=False)
class WindowSummary(_WindowStatistics):
    """Window statistics of one run, computed inside the compiled loop: what
    :func:`simulate` returns with ``record="window"`` (no time series is stored).

    The figures are those of the full trace over the same samples (the trace's
    :meth:`SimulationResult.max_abs`, :meth:`~SimulationResult.peak_to_peak` and
    :meth:`~SimulationResult.stuck_fraction` give the same numbers), as floats.

    Attributes
    ----------
    names : tuple of str
        Signals summarised: the plant outputs, then ``friction`` and ``applied``.
    minimum, maximum : dict of str to float
        Extremes of each signal over the window (the plant's units).
    stuck_fraction : float
        Fraction of the window's steps spent stuck.
    longest_stuck : float
        Longest run of consecutive stuck steps in the window, s.
    t_start, t_end : float
        The window actually used, [t_start, t_end) in s.
    dt : float
        Step, s.
    n_steps : int
        Steps of the whole run.
    """

    dt: float
    n_steps: int

    _value = staticmethod(float)

    def _summary(self):
        rows = self._rows([], [("step", self.dt, "ms"), ("steps", self.n_steps, "")])
        return f"WindowSummary: {self.t_end - self.t_start:.4g} s of {self.n_steps} steps", rows


@dataclass(repr=False)
class BatchSummary(_WindowStatistics):
    """Window statistics of a batch, one entry per case, without time series.

    Attributes
    ----------
    names : tuple of str
        Signals summarised: the plant outputs, then ``friction`` and ``applied``.
    minimum, maximum : dict of str to ndarray
        Per-case extremes over the window, shape (n_cases,).
    stuck_fraction : ndarray
        Per-case fraction of window steps spent stuck.
    longest_stuck : ndarray
        Per-case longest run of consecutive stuck steps in the window, s. Under dither
        the wheel is held for a step or so at each zero crossing; stick-slip holds it
        for a large part of the cycle: this tells the two apart where the fraction
        cannot.
    t_start, t_end : float
        The window actually used, [t_start, t_end) in s.
    """

    def _summary(self):
        rows = self._rows([("cases", int(np.size(self.stuck_fraction)), "")], [])
        return f"BatchSummary: {np.size(self.stuck_fraction)} cases", rows

    def case(self, c: int, dt: float, n_steps: int) -> WindowSummary:
        """The statistics of case ``c`` as a :class:`WindowSummary` (step ``dt``, s,
        runs of ``n_steps`` steps)."""
        return WindowSummary(
            names=self.names, minimum={k: float(v[c]) for k, v in self.minimum.items()},
            maximum={k: float(v[c]) for k, v in self.maximum.items()},
            stuck_fraction=float(self.stuck_fraction[c]),
            longest_stuck=float(self.longest_stuck[c]), t_start=self.t_start,
            t_end=self.t_end, dt=float(dt), n_steps=int(n_steps))


def batch_summary(names, stats, infos, window: slice, dt: float) -> BatchSummary:
    """The :class:`BatchSummary` of the compiled loop's window statistics: ``stats``
    (one (len(names), 2) array of minima and maxima per case) and ``infos`` (the loop's
    counters per case) over the reported steps ``window`` of step ``dt``."""
    st = np.stack(stats)  # (cases, signals, 2)
    counts = np.array([info[3] for info in infos], dtype=float)
    lo, hi = window.start, window.stop
    return BatchSummary(names=tuple(names),
                        minimum={nm: st[:, k, 0].copy() for k, nm in enumerate(names)},
                        maximum={nm: st[:, k, 1].copy() for k, nm in enumerate(names)},
                        stuck_fraction=counts / (hi - lo),
                        longest_stuck=np.array([info[4] for info in infos]) * dt,
                        t_start=float(lo * dt), t_end=float((hi - 1) * dt + dt))


# --------------------------------------------------------------------------- running


def _run_arrays(N: int, p: int, n: int, store: int, m: int, iv: int, extra: int = 0):
    """The loop's output arrays for one run of ``N`` kept samples: outputs Y (p, N), the
    velocity (its row of Y: the loop writes the exact one there), friction, applied
    torque, ``extra`` rows for a law's own signals (one array), the stuck flags, the
    states (with ``store`` 2) and the ``m`` exogenous inputs. Without ``store`` they are
    one sample of scratch space (the loop writes none).

    Each run allocates its own, on the thread that runs it, as separate runs would, so
    that a batch's memory behaves as that of its runs one by one. One block for a whole
    batch is large enough for numpy to ask for transparent huge pages, whose first
    touch can make the kernel compact memory on a busy machine: 64 runs of 40 s at 1 ms
    of a 15-state plant (a 205 MB block) took a median 988 ms of thread CPU that way,
    against 662 ms with one allocation per run (and 671 ms run one by one)."""
    N = N if store else 1
    F = np.empty((p + 2 + extra, N))
    Y = F[:p]
    X = np.empty((N, n)) if store > 1 else np.empty((1, n))
    return (Y, Y[iv], F[p], F[p + 1], F[p + 2:], np.empty(N, dtype=np.bool_), X,
            np.empty((m, N)))


def _kept(n: int, every: int) -> int:
    """Samples kept of ``n`` steps, one every ``every`` steps from step 0."""
    return -(-n // every)


def _run(dplant: DiscretePlant, prog: InputProgram, n, x0, law, bound, store, every, lo,
         hi):
    from toolkit.simulation import kernel as _kernel

    MT, NT, bdf, dv, dyf, iv = dplant.kernel_arrays
    nx, p, m = dplant.nstates, len(dplant.output_labels), len(dplant.exo_labels)
    v_start = float(dplant.C[iv] @ x0 + dv @ prog.samples(0, 1)[:, 0])
    params = np.concatenate([law, [dplant.g, v_start]])
    Y, V, T, TD, _, S, X, UO = _run_arrays(_kept(n, every), p, nx, store, m, iv)
    stats = np.empty((p + 2, 2))
    info = np.zeros(_kernel.NINFO, dtype=np.int64)
    _kernel.run_case(MT, NT, bdf, dv, dyf, iv, prog.kinds, prog.par, prog.U, prog.G,
                     prog.dt, n, x0, params, bound, Y, V, T, TD, S, X, UO, store, every,
                     lo, hi, stats, info)
    return Y, V, T, TD, S, X, UO, stats, info


def _raise_divergence(dplant: DiscretePlant, info, bound, where: str = "", prog=None,
                      stable: bool = False) -> None:
    i, k = int(info[1]), int(info[2])
    if stable:  # the loop passed check_loop: large inputs, not an unstable loop
        largest = None if prog is None else prog.peak()
        peak = "" if largest is None else (
            f"; the largest input is {largest:.4g} in magnitude")
        why = (f"the linear loop is stable, so the inputs drove it beyond the bound{peak}; "
               f"check their size and units")
    else:
        why = "the plant or its closed loop is unstable"
    raise DivergenceError(
        f"{where}simulation diverged: state {k} ({dplant.state_labels[k]!r}) exceeded "
        f"{bound:g} in magnitude or became NaN at t = {(i + 1) * dplant.dt:.9g} s "
        f"(step {i + 1}); {why}")


def _check_run_memory(dplant, n, states, cases, max_memory, duration, stored=True,
                      decimate=1, array_inputs=None) -> None:
    from toolkit.simulation.resources import check_memory

    needed = run_memory(dplant, n, states, cases, decimate=decimate, stored=stored,
                        array_inputs=array_inputs)
    what = (f"a run of duration {duration!r} s at dt={dplant.dt!r} s ({counted(n, 'step')}"
            f"{f', {cases} cases' if cases > 1 else ''})")
    check_memory(needed, max_memory, what, "duration")


def _check_flags(allow_unstable, check_step) -> None:
    for name, value in (("allow_unstable", allow_unstable), ("check_step", check_step)):
        if not isinstance(value, bool | np.bool_):
            raise check.ParameterTypeError(name, f"{name} must be True or False, got "
                                                 f"{value!r}")


def _bound(bound) -> float:
    return check.positive("bound", bound)


def _result(dplant, UO, n, law_obj, Y, V, T, TD, S, X, states, every=1,
            cls=SimulationResult, **extra) -> SimulationResult:
    """The run's result (``cls``, with the ``extra`` fields of a subclass)."""
    t = (np.arange(_kept(n, every)) * every) * dplant.dt
    outputs = {nm: Y[k] for k, nm in enumerate(dplant.output_labels)}
    outputs[VELOCITY] = V
    ins = {nm: UO[j] for j, nm in enumerate(dplant.exo_labels)}
    return cls(t=t, outputs=outputs, velocity=V, friction=T, applied=TD, stuck=S,
               states=X if states else None, dt=dplant.dt, inputs=ins, law=law_obj,
               state_labels=dplant.state_labels, input_labels=dplant.input_labels,
               name=dplant.name, decimate=every, **extra)


def _record_args(record, decimate, window, states):
    """Check ``record``, ``decimate`` and ``window`` of :func:`simulate`."""
    check.choice("record", record, RECORDS)
    if isinstance(decimate, bool) or not isinstance(decimate, int | np.integer) \
            or decimate < 1:
        raise check.ParameterError(
            "decimate", f"decimate must be an integer >= 1 (keep every decimate-th step), "
                        f"got {decimate!r}")
    if record == "window":
        if decimate != 1:
            raise check.ParameterError(
                "decimate", f"decimate applies to a stored trace (record='trace'); "
                            f"record='window' stores none, got decimate={decimate!r}")
        if states:
            raise check.ParameterError(
                "states", "states=True needs a stored trace (record='trace'); "
                          "record='window' stores none")
    elif window is not None:
        raise check.ParameterError(
            "window", f"window applies to record='window'; a trace (record='trace') is "
                      f"windowed by its methods, got window={window!r}")
    return int(decimate), _window_arg(window)


def simulate(plant, friction: Karnopp, duration: float, dt: float | None = None,
             inputs: Mapping[str, float | np.ndarray | Callable | Dither] | None = None,
             x0=None, states: bool = False, *, breakaway: str = "coulomb",
             bound: float = 1e30, allow_unstable: bool = False,
             check_step: bool = True, max_memory: float | None = None,
             decimate: int = 1, record: str = "trace",
             window: tuple | None = None) -> SimulationResult | WindowSummary:
    """Simulate ``plant`` with the raw friction law (paper eq. 1, 4-7).

    Parameters
    ----------
    plant : control.StateSpace
        Continuous plant with input ``friction`` and output ``velocity`` (module
        docstring). Units are the plant's; SI (rad, rad/s, N m) throughout the toolkit.
    friction : Karnopp, Stribeck or LuGre
        The law: Coulomb torque Tc, stiction Ts, band vc, in the coordinate of the
        plant's ``friction`` input and ``velocity`` output. A
        :class:`~toolkit.friction.laws.Stribeck` or :class:`~toolkit.friction.laws.LuGre` law
        is run by
        :func:`toolkit.simulation.simulate_laws.simulate_law` (``breakaway`` then does not apply).
    duration : float
        Length of the run, s, >= dt. The run has ``n_steps = duration / dt`` samples.
    dt : float, optional
        Step, s, > 0: the zero-order-hold discretisation step and the law's sampling.
        Default: :func:`toolkit.simulation.steps.resolving_step`, 1 ms without a dither and a step
        that resolves every dither among ``inputs`` otherwise; a longer step given with
        a dither gets a :class:`toolkit.simulation.steps.StepWarning` naming the step needed. The
        step used is ``result.dt``.
    inputs : dict, optional
        Exogenous input name -> constant, array of length n_steps or n_steps + 1,
        vectorised callable of t (s), or :class:`~toolkit.friction.dither.Dither` (at least 8
        steps per period). Inputs not given are 0.
    x0 : array_like, optional
        Initial state (n_states,); default zeros.
    states : bool
        Keep the state trajectory in ``result.states``.
    breakaway : {"coulomb", "stiction"}
        Friction over a step that leaves zero velocity: ``Tc`` (default) or ``Ts`` (eq.
        1a literally). See the module docstring.
    bound : float
        A state beyond ``bound`` in magnitude (or NaN) stops the run with
        :class:`DivergenceError`.
    allow_unstable, check_step : bool
        See :func:`check_loop`: by default an unstable linear loop and a step that
        cannot resolve the plant's fastest mode are refused before the run.
    max_memory : float, optional
        Bytes the run's arrays may take (:func:`run_memory`); default half of the
        memory available (:func:`toolkit.simulation.resources.memory_limit`). A longer run is
        refused before anything is allocated.
    decimate : int
        Keep every ``decimate``-th step of the trace (steps 0, decimate, 2 decimate,
        ...; default 1, every step). The simulation itself runs at ``dt`` and the kept
        samples are bitwise those of the full trace; ``result.dt`` is the step and
        ``result.decimate`` the decimation. Memory falls by the same factor.
    record : {"trace", "window"}
        ``"trace"`` (default): return the time series. ``"window"``: return only the
        statistics over ``window`` (:class:`WindowSummary`: extremes of every output,
        the friction and the applied torque, stuck fraction, longest stuck stretch),
        computed inside the compiled loop; no time series is stored, so memory does
        not grow with the run (constants and dithers are generated inside the loop;
        only array and callable inputs are sampled up front).
    window : (t_start, t_end), optional
        With ``record="window"``: the samples ``t_start <= t < t_end`` (s; either end
        may be None; default the whole run).

    Returns
    -------
    SimulationResult or WindowSummary
        The trace, or with ``record="window"`` its window statistics.

    Raises
    ------
    ValueError
        Bad plant, law, times or inputs, before anything is computed
        (:class:`~toolkit.errors.ParameterError`, naming the parameter); an unstable
        loop or too long a step (:func:`check_loop`); a run whose stuck flag chatters,
        changing at most steps (the step does not resolve the stick events).
    DivergenceError
        A state overflowed: the message gives the time and the state.

    Examples
    --------
    A 2 kg mass sliding at 1 m/s against 4 N of Coulomb friction stops after
    ``m v0 / Tc = 0.5`` s and stays stuck (stiction 5 N, nothing pushes it):

    >>> import control as ct
    >>> from toolkit.friction.karnopp import Karnopp
    >>> from toolkit.simulation.simulator import simulate
    >>> mass = ct.ss([[0.0]], [[0.5]], [[1.0]], 0.0, inputs=["friction"], outputs=["velocity"])
    >>> run = simulate(mass, Karnopp(Tc=4.0, Ts=5.0, vc=1e-9), 1.0, 1e-3, x0=[1.0])
    >>> i = int(run.stuck.argmax())   # the first stuck step: v reaches zero within it
    >>> round(float(run.t[i]) + 1e-3, 12)   # ... and it ends at m v0 / Tc, s
    0.5
    >>> run.stuck_fraction(0.6, 1.0), float(abs(run.velocity[-1]))
    (1.0, 0.0)
    """
    from toolkit.simulation.steps import step_for

    dt = step_for(dt, plant, friction, inputs)
    check.positive("duration", duration)  # before any work on the plant
    if _is_other_law(friction):  # Stribeck or LuGre: toolkit.simulation.simulate_laws
        from toolkit.simulation.simulate_laws import simulate_law

        check.choice("breakaway", breakaway, BREAKAWAY)
        _check_flags(allow_unstable, check_step)
        if not allow_unstable:  # the step of these laws is sub-divided: stability only
            _refuse_unstable(np.linalg.eigvals(check_plant(plant, "plant").A))
        return simulate_law(plant, friction, duration, dt, inputs, x0, states, bound=bound,
                            decimate=decimate, record=record, window=window)
    dplant = discretize(plant, dt)
    _check_flags(allow_unstable, check_step)
    check_loop(dplant, allow_unstable=allow_unstable, check_step=check_step)
    n = n_steps_for(duration, dplant.dt)
    if not isinstance(states, bool | np.bool_):
        raise check.ParameterTypeError("states", f"states must be True or False, got {states!r}")
    every, win = _record_args(record, decimate, window, states)
    summary = record == "window"
    _check_run_memory(dplant, n, bool(states), 1, max_memory, duration, stored=not summary,
                      decimate=every, array_inputs=_array_inputs(inputs))
    law = _law_array(friction, breakaway)
    prog = input_program(dplant, inputs, n)
    x = _initial_state(dplant, x0)
    bound = _bound(bound)
    if summary:
        w = _window_steps(n, dplant.dt, *win)
        lo, hi, store = w.start, w.stop, 0
    else:
        lo = hi = 0
        store = 2 if states else 1
    Y, V, T, TD, S, X, UO, stats, info = _run(dplant, prog, n, x, law, bound, store, every,
                                              lo, hi)
    if info[0] != 0:
        _raise_divergence(dplant, info, bound, prog=prog, stable=not allow_unstable)
    if check_step:
        _check_stick_events(dplant, int(info[5]), n)
    if summary:
        names = (*dplant.output_labels, *_EXTRA_SIGNALS)
        return batch_summary(names, [stats], [info], w, dplant.dt).case(0, dplant.dt, n)
    return _result(dplant, UO, n, friction, Y, V, T, TD, S, X, states, every)


_CASE_KEYS = ("friction", "inputs", "x0")


def _case_step(plant, case: Mapping, friction) -> float:
    """The step one case of a batch needs, s (:func:`toolkit.simulation.steps.resolving_step`)."""
    from toolkit.simulation.steps import resolving_step

    return resolving_step(plant, case.get("friction", friction), case.get("inputs"))[0]


def _batch_step(plant, cases, dt, friction, needs: Sequence[float] | None = None):
    """The step of a batch: ``dt``, or the shortest step resolving every case's dither;
    one warning for the case that needs the shortest when ``dt`` is longer. ``needs``:
    the steps the cases need (:func:`_case_step`), computed here when not given."""
    from toolkit.simulation.steps import step_for

    if isinstance(cases, Mapping) or not isinstance(cases, Sequence) or len(cases) == 0 \
            or not all(isinstance(case, Mapping) for case in cases):
        return step_for(dt)  # the case checks give the error
    if needs is None:
        needs = [_case_step(plant, case, friction) for case in cases]
    c = int(np.argmin(needs))
    if dt is None:
        return float(needs[c])
    law = cases[c].get("friction", friction)
    return step_for(dt, plant, law, cases[c].get("inputs"), stacklevel=4)


def run_threaded(work, n_cases: int, workers: int, *, compiled: bool) -> None:
    """Run ``work(indices)`` over the cases numbered 0 to ``n_cases - 1`` on up to
    ``workers`` threads (the compiled kernels release the GIL); thread j takes the cases
    j, j + workers, and so on. When the kernel is not ``compiled`` yet, the first case
    runs alone first, so that it compiles once, before the threads start."""
    todo = list(range(n_cases))
    if not compiled and todo:
        work(todo[:1])
        todo = todo[1:]
    chunks = [todo[k::workers] for k in range(min(workers, len(todo)))]
    if len(chunks) == 1:
        work(chunks[0])
    elif chunks:
        with ThreadPoolExecutor(max_workers=len(chunks)) as pool:
            for f in [pool.submit(work, ch) for ch in chunks]:
                f.result()


def simulate_batch(plant, cases: Sequence[Mapping], duration: float, dt: float | None = None,
                   x0=None,
                   workers: int = 2, *, friction: Karnopp | None = None,
                   summary: tuple | None = None, states: bool = False,
                   breakaway: str = "coulomb", bound: float = 1e30,
                   allow_unstable: bool = False, check_step: bool = True,
                   max_memory: float | None = None):
    """Run many parameter sets on one plant, on ``workers`` threads.

    Parameters
    ----------
    plant : control.StateSpace
        As for :func:`simulate`; discretised once.
    cases : sequence of dict
        One dict per case with optional keys ``"friction"`` (a Karnopp; default the
        ``friction`` argument), ``"inputs"`` (as for :func:`simulate`) and ``"x0"``
        (default the ``x0`` argument).
    duration, dt : float
        As for :func:`simulate`, s; the default step resolves the dither of every case
        (the shortest of their :func:`toolkit.simulation.steps.resolving_step`), and a longer step
        given gets one :class:`toolkit.simulation.steps.StepWarning`.
    x0 : array_like, optional
        Initial state for cases without their own.
    workers : int
        Threads, >= 1. The compiled loop releases the GIL, so 2 threads use 2 cores.
    friction : Karnopp, optional
        Law for cases without their own.
    summary : (t_start, t_end) or None
        ``None``: return full results. A window (either end may be None): return a
        :class:`BatchSummary` of per-case window statistics, storing no time series.
    states, breakaway, bound, allow_unstable, check_step, max_memory
        As for :func:`simulate` (``states`` only without ``summary``; the stuck-flag
        chatter test of ``check_step`` only on full results; ``max_memory`` bounds the
        arrays of all cases together).

    Returns
    -------
    list of SimulationResult, or BatchSummary
        Each result is bitwise identical to the :func:`simulate` call of the same case,
        and holds its own arrays, allocated by the thread that ran it.
    """
    other_laws = summary is not None and isinstance(cases, Sequence) \
        and not isinstance(cases, Mapping) \
        and any(isinstance(c, Mapping) and _is_other_law(c.get("friction", friction))
                for c in cases)
    # A given step is checked against the dithers on the threads, beside the runs (the
    # check costs about a quarter of a short run, and it only warns)
    given = dt if dt is not None and not other_laws else None
    dt = check.positive("dt", dt) if given is not None else _batch_step(plant, cases, dt,
                                                                          friction)
    if other_laws:  # Stribeck or LuGre laws: toolkit.simulation.simulate_laws
        from toolkit.simulation.simulate_laws import simulate_law_batch

        _check_flags(allow_unstable, check_step)
        if not allow_unstable:
            _refuse_unstable(np.linalg.eigvals(check_plant(plant, "plant").A))
        return simulate_law_batch(plant, cases, duration, dt, x0, workers, friction=friction,
                                  summary=summary, bound=bound)
    dplant = discretize(plant, dt)
    _check_flags(allow_unstable, check_step)
    check_loop(dplant, allow_unstable=allow_unstable, check_step=check_step)
    n = n_steps_for(duration, dplant.dt)
    workers = check.integer("workers", workers, 1)
    bound = _bound(bound)
    if isinstance(cases, Mapping) or not isinstance(cases, Sequence) or len(cases) == 0:
        raise check.ParameterError(
            "cases", f"cases must be a non-empty sequence of dicts, got {cases!r:.80}")
    _check_run_memory(dplant, n, bool(states) and summary is None, len(cases), max_memory,
                      duration, stored=summary is None,
                      array_inputs=max((_array_inputs(c.get("inputs")) for c in cases
                                        if isinstance(c, Mapping)), default=0))
    for c, case in enumerate(cases):
        if not isinstance(case, Mapping):
            raise check.ParameterError(
                f"cases[{c}]", f"cases[{c}] must be a dict, got {type(case).__name__}")
        unknown = set(case) - set(_CASE_KEYS)
        if unknown:
            raise check.ParameterError(
                f"cases[{c}]", f"cases[{c}] has unknown keys {sorted(unknown)!r}; allowed: "
                               f"{list(_CASE_KEYS)!r}")
        if case.get("friction", friction) is None:
            raise check.ParameterError(
                f"cases[{c}]", f"cases[{c}] has no 'friction' and no default friction= was given")

    def prepare(c):
        case = cases[c]
        law_obj = case.get("friction", friction)
        try:
            law = _law_array(law_obj, breakaway)
            U = input_program(dplant, case.get("inputs"), n)
            x = _initial_state(dplant, case.get("x0", x0))
        except check.ParameterError as exc:
            return type(exc)(exc.parameter, f"cases[{c}]: {exc}")
        except (ValueError, TypeError) as exc:
            return type(exc)(f"cases[{c}]: {exc}")
        return (law_obj, law, U, x)

    # Input sampling (numpy, which releases the GIL in its loops) runs on the workers
    # too; every case is checked before any of them is simulated.
    if workers > 1 and len(cases) > 1:
        with ThreadPoolExecutor(max_workers=workers) as pool:
            prepared = list(pool.map(prepare, range(len(cases))))
    else:
        prepared = [prepare(c) for c in range(len(cases))]
    for item in prepared:
        if isinstance(item, Exception):
            raise item
    if summary is None:
        lo = hi = 0
        store = 2 if states else 1
    else:
        if not isinstance(summary, tuple | list) or len(summary) != 2:
            raise check.ParameterError(
                "summary", f"summary must be None or a (t_start, t_end) pair, got {summary!r}")
        w = _window_steps(n, dplant.dt, summary[0], summary[1])
        lo, hi, store = w.start, w.stop, 0
    out: list = [None] * len(prepared)
    needs = [math.inf] * len(prepared)

    def work(indices):
        for c in indices:
            if given is not None:
                needs[c] = _case_step(plant, cases[c], friction)
            _, law, U, x = prepared[c]
            out[c] = _run(dplant, U, n, x, law, bound, store, 1, lo, hi)

    from toolkit.simulation import kernel as _kernel

    run_threaded(work, len(prepared), workers, compiled=bool(_kernel.run_case.signatures))
    if given is not None:
        _batch_step(plant, cases, given, friction, needs)
    for c, res in enumerate(out):
        if res[-1][0] != 0:
            _raise_divergence(dplant, res[-1], bound, where=f"cases[{c}]: ",
                              prog=prepared[c][2], stable=not allow_unstable)
        if check_step and summary is None:
            _check_stick_events(dplant, int(res[-1][5]), n, where=f"cases[{c}]: ")
    if summary is None:
        return [_result(dplant, res[6], n, prepared[c][0], *res[:6], states)
                for c, res in enumerate(out)]
    names = (*dplant.output_labels, *_EXTRA_SIGNALS)
    return batch_summary(names, [res[7] for res in out], [res[8] for res in out], w,
                         dplant.dt)
