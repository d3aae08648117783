"""The exogenous inputs of a run: validated, and turned into the input program the
compiled loop evaluates step by step.

Constants and :class:`~toolkit.friction.dither.Dither` signals are generated inside the
loop from their parameters; arrays and other callables are sampled up front (see
:mod:`toolkit.simulation.simulator`, "Arrays and lengths", for their lengths). The
tracking rate may be given as ``rate=`` beside ``inputs`` (:func:`with_rate`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from toolkit.core import checks as check
from toolkit.core.signature import keywords
from toolkit.friction.dither import Dither
from toolkit.linear.plant import FRICTION
from toolkit.simulation.discrete import DiscretePlant

__all__ = ["InputProgram", "input_program", "input_samples", "initial_state",
           "count_array_inputs", "with_rate", "cases_with_rate", "MIN_STEPS_PER_DITHER_PERIOD"]

#: fewest steps per dither period a run accepts: a dither input sampled more coarsely
#: is refused
MIN_STEPS_PER_DITHER_PERIOD = 8


def _dither_check(name: str, d: Dither, dt: float) -> None:
    if d.period / dt < MIN_STEPS_PER_DITHER_PERIOD:
        raise check.ParameterError(
            f"inputs[{name!r}]",
            f"inputs[{name!r}]: a dither of frequency {d.frequency!r} Hz has "
            f"{d.period / dt:.3g} steps per period at dt={dt!r}; at least "
            f"{MIN_STEPS_PER_DITHER_PERIOD} are needed (dt <= {d.period / 8:.3g} s)")


@keywords
@dataclass(frozen=True)
class InputProgram:
    """The exogenous inputs of a run as the compiled loop generates them, step by step.

    Constants and :class:`~toolkit.friction.dither.Dither` signals are evaluated inside the loop
    from their parameters (nothing of the length of the run is stored); arrays and
    other callables are sampled up front into ``U``, one row each. Built and validated
    by :func:`input_program`; the fields are those of the input program of
    :mod:`toolkit.simulation.kernel`.

    Parameters
    ----------
    kinds, par, U, G, dt
        The attributes of the same names.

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
        from toolkit.simulation import kernel as K  # numba: loaded once a run is made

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
        """The inputs at steps ``first`` .. ``first + count - 1`` as an (m, count) array.

        Parameters
        ----------
        first : int
            The first step.
        count : int
            The number of steps.
        """
        from toolkit.simulation import kernel as _kernel  # numba: loaded once a run is made

        out = np.empty((self.kinds.size, count))
        _kernel.input_table(self.kinds, self.par, self.U, self.G, self.dt, first, out)
        return out


def _generated(spec) -> bool:
    """Whether an input spec is generated inside the loop (a number or a Dither)."""
    return type(spec) is Dither or (
        isinstance(spec, int | float | np.integer | np.floating) and not isinstance(spec, bool))


@keywords
def count_array_inputs(inputs) -> int:
    """How many of ``inputs`` are sampled into arrays (callables and arrays).

    Parameters
    ----------
    inputs : dict or None
        As for :func:`toolkit.simulation.simulator.simulate`.

    Returns
    -------
    int
        0 for anything but a mapping (its check comes later).
    """
    if not isinstance(inputs, Mapping):
        return 0
    return sum(not _generated(spec) for spec in inputs.values())


def _sampled_callable(name: str, spec, nf: int, dt: float) -> np.ndarray:
    """A callable input (or a Dither subclass) sampled at the ``nf + 1`` loop steps."""
    if isinstance(spec, Dither):
        _dither_check(name, spec, dt)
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
    return col


def _sampled_array(name: str, spec, n: int) -> np.ndarray:
    """An array input of ``n`` or ``n + 1`` samples, as ``n + 1`` (the last one held)."""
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
    return col


def _stacked(rows: list[np.ndarray]) -> np.ndarray:
    """Rows of different lengths, zero-padded into one array ((0, 1) without rows)."""
    if not rows:
        return np.zeros((0, 1))
    out = np.zeros((len(rows), max(r.size for r in rows)))
    for r, col in enumerate(rows):
        out[r, :col.size] = col
    return out


def _input_column(dplant: DiscretePlant, name: str) -> int:
    """The column of exogenous input ``name`` (a ParameterError naming ``inputs`` if none)."""
    if name not in dplant.exo_labels:
        what = ("the friction input is produced by the law, not given"
                if name == FRICTION else f"allowed: {list(dplant.exo_labels)!r}")
        raise check.ParameterError(
            "inputs", f"inputs has an unknown input name {name!r}; {what}")
    return dplant.exo_labels.index(name)


class _ProgramBuilder:
    """The input program of :func:`input_program`, filled one input at a time."""

    def __init__(self, K, m: int, n: int, substeps: int, dt: float):
        self.K, self.n, self.substeps, self.dt = K, n, substeps, dt
        self.nf = n * substeps
        self.kinds = np.full(m, K.IN_CONSTANT, dtype=np.int64)
        self.par = np.zeros((m, K.NPAR))
        self.rows: list[np.ndarray] = []
        self.gauss: list[np.ndarray] = []

    def dither(self, j: int, spec: Dither) -> None:
        """A Dither generated inside the loop (a Gaussian one from its samples)."""
        K, par = self.K, self.par
        waves = {"sine": K.IN_SINE, "triangle": K.IN_TRIANGLE, "square": K.IN_SQUARE,
                 "gaussian": K.IN_GAUSSIAN}
        self.kinds[j] = waves[spec.waveform]
        par[j, :6] = (spec.amplitude, 2.0 * math.pi * spec.frequency, spec.frequency,
                      spec.phase / (2.0 * math.pi), spec.phase, spec.ramp)
        if spec.waveform == "gaussian":
            kmax = max(0, math.floor(spec.frequency * (self.nf * self.dt) + par[j, 3])) + 2
            par[j, 6] = len(self.gauss)
            self.gauss.append(spec.gaussian_samples(kmax)[:kmax + 1])

    def constant(self, j: int, name: str, spec) -> None:
        """A finite constant."""
        value = float(spec)
        if not math.isfinite(value):
            raise check.ParameterError(
                f"inputs[{name!r}]", f"inputs[{name!r}] must be finite, got {value!r}")
        self.par[j, 0] = value

    def sampled(self, j: int, name: str, col: np.ndarray, hold: int) -> None:
        """Samples held over ``hold`` loop steps each."""
        if not np.all(np.isfinite(col)):
            raise check.ParameterError(
                f"inputs[{name!r}]", f"inputs[{name!r}] must be finite, got values "
                                     f"containing NaN or inf")
        self.kinds[j] = self.K.IN_ARRAY
        self.par[j, 6], self.par[j, 7] = len(self.rows), hold
        self.rows.append(col)

    def program(self) -> InputProgram:
        return InputProgram(kinds=self.kinds, par=self.par, U=_stacked(self.rows),
                            G=_stacked(self.gauss), dt=float(self.dt))


@keywords
def input_program(dplant: DiscretePlant, inputs: Mapping | None, n: int, *,
                  substeps: int = 1, dt: float | None = None) -> InputProgram:
    """Validate ``inputs`` of a run of ``n`` steps of ``dplant`` and build its program.

    Parameters
    ----------
    dplant : DiscretePlant
        The plant at the reporting step (labels, and the step the dither is checked at).
    inputs : dict or None
        As for :func:`toolkit.simulation.simulator.simulate`.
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

    See Also
    --------
    input_samples : the values the program generates.
    """
    from toolkit.simulation import kernel as K  # numba: imported when a run is about to start

    dt = dplant.dt if dt is None else dt
    if inputs is not None and not isinstance(inputs, Mapping):
        raise check.ParameterTypeError(
            "inputs", f"inputs must be a mapping of input name to value, got "
                      f"{type(inputs).__name__}")
    build = _ProgramBuilder(K, len(dplant.exo_labels), n, substeps, dt)
    for name, spec in (inputs or {}).items():
        j = _input_column(dplant, name)
        if type(spec) is Dither:
            _dither_check(name, spec, dplant.dt)
            build.dither(j, spec)
        elif _generated(spec):
            build.constant(j, name, spec)
        elif isinstance(spec, Dither) or callable(spec):
            build.sampled(j, name, _sampled_callable(name, spec, build.nf, dt), 1)
        else:
            build.sampled(j, name, _sampled_array(name, spec, n), substeps)
    return build.program()


@keywords
def input_samples(dplant: DiscretePlant, inputs: Mapping | None, n: int) -> np.ndarray:
    """Exogenous input samples at t_0 .. t_n as an (m, n + 1) array (validated): the
    values the compiled loop generates.

    Parameters
    ----------
    dplant : DiscretePlant
        The discretised plant.
    inputs : dict or None
        As for :func:`toolkit.simulation.simulator.simulate`.
    n : int
        Steps.

    Returns
    -------
    ndarray

    See Also
    --------
    input_program
    """
    return input_program(dplant, inputs, n).samples(0, n + 1)


@keywords
def initial_state(dplant: DiscretePlant, x0) -> np.ndarray:
    """The initial state of a run, checked: zeros for ``x0=None``.

    Parameters
    ----------
    dplant : DiscretePlant
        The discretised plant (its number of states).
    x0 : array_like or None
        Initial state, shape (n_states,).

    Returns
    -------
    ndarray
    """
    n = dplant.nstates
    if x0 is None:
        return np.zeros(n)
    x = check.finite_array("x0", x0)
    if x.shape != (n,):
        raise check.ParameterError(
            "x0", f"x0 must have shape ({n},) (the plant's states), got shape {x.shape}")
    return np.ascontiguousarray(x)


@keywords
def with_rate(inputs: Mapping | None, *, rate=None) -> Mapping | None:
    """``inputs`` with the tracking rate ``rate`` (rad/s) as its ``"rate"`` input.

    The analyses that take ``inputs={"rate": ...}`` also take ``rate=`` directly; this
    merges the two. ``rate=None`` leaves ``inputs`` as it is (the same object).

    Parameters
    ----------
    inputs : dict or None
        Exogenous inputs, as for :func:`toolkit.simulation.simulator.simulate`.
    rate : float, array, callable or Dither, optional
        The ``"rate"`` input (the tracking rate, rad/s).

    Returns
    -------
    dict or None

    Raises
    ------
    ParameterError
        ``parameter="rate"`` when ``inputs`` has a ``"rate"`` too.
    """
    if rate is None:
        return inputs
    if isinstance(inputs, Mapping) and "rate" in inputs:
        raise check.ParameterError(
            "rate", "the rate is given twice, as rate= and as inputs['rate']; give one")
    if inputs is not None and not isinstance(inputs, Mapping):
        return inputs  # input_program refuses it, naming inputs
    return {**(inputs or {}), "rate": rate}


@keywords
def cases_with_rate(cases, *, rate=None):
    """The cases of a batch with the batch's ``rate`` among their inputs
    (:func:`with_rate` for each case).

    Parameters
    ----------
    cases : sequence of dict
        The cases (keys ``"friction"``, ``"inputs"``, ``"x0"``); anything else is
        returned as it is, for the batch's checks to refuse.
    rate : float, optional
        The tracking rate, rad/s (None: the cases as they are).

    Returns
    -------
    list of dict or the cases given

    Raises
    ------
    ParameterError
        ``parameter="rate"`` for a case with an ``inputs["rate"]`` of its own (the
        message names the case).
    """
    if rate is None or isinstance(cases, Mapping) or not isinstance(cases, Sequence):
        return cases
    out = []
    for c, case in enumerate(cases):
        if not isinstance(case, Mapping):
            out.append(case)  # the case checks give the error
            continue
        try:
            out.append({**case, "inputs": with_rate(case.get("inputs"), rate=rate)})
        except check.ParameterError as exc:
            raise type(exc)(exc.parameter, f"cases[{c}]: {exc}") from None
    return out
