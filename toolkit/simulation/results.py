"""What a run returns: the trace (:class:`SimulationResult`), the window statistics of
one run (:class:`WindowSummary`) or of a batch (:class:`BatchSummary`), and the windows
of samples they read.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from toolkit.core import checks as check
from toolkit.core import summary as _summary
from toolkit.core.signature import keywords
from toolkit.friction.karnopp import Karnopp
from toolkit.linear.plant import FRICTION

__all__ = ["SimulationResult", "WindowSummary", "BatchSummary", "batch_summary",
           "window_steps", "check_record", "EXTRA_SIGNALS", "RECORDS"]

#: the signals of a result beside the plant outputs
EXTRA_SIGNALS = ("friction", "applied")
RECORDS = ("trace", "window")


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


@keywords
def window_steps(n: int, dt: float, t_start, t_end) -> slice:
    """The steps of a run of ``n`` steps of ``dt`` with ``t_start <= t < t_end``.

    The same steps, bitwise, as a trace's window over ``t = arange(n) * dt``, without
    building its time axis (a time within 1e-9 steps of a sample counts as that
    sample).

    Parameters
    ----------
    n : int
        Steps of the run.
    dt : float
        Step, s.
    t_start, t_end : float or None
        The window, s (None: the run's start or end).

    Returns
    -------
    slice
        Steps ``lo`` to ``hi - 1``.

    Raises
    ------
    ParameterError
        ``parameter="window"`` for a window holding no sample.
    """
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


@keywords
def check_record(record, *, decimate, window, states) -> tuple[int, tuple]:
    """Check ``record``, ``decimate``, ``window`` and ``states`` of a run.

    Parameters
    ----------
    record, decimate, window, states
        As for :func:`toolkit.simulation.simulator.simulate`.

    Returns
    -------
    (int, (t_start, t_end))
        The decimation and the window (``(None, None)`` without one).
    """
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


@keywords
@dataclass(repr=False)
class SimulationResult(_summary.Summary):
    """One run of :func:`toolkit.simulation.simulator.simulate`. Arrays have one entry
    per kept sample: every step (t_i = i dt), or every ``decimate``-th step (t = 0,
    decimate dt, ...).

    Parameters
    ----------
    t, outputs, velocity, friction, applied, stuck, states, dt, inputs, law, state_labels
        The attributes of the same names.
    input_labels
        The attributes of the same names.
    name
        The simulated system's name (``""``: none).
    decimate
        The attributes of the same names.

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
        """An output by name, or ``"friction"`` / ``"applied"``.

        Parameters
        ----------
        name : str
            An output's name, or ``"friction"`` or ``"applied"``.
        """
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
        """max - min of a signal over samples with t_start <= t < t_end.

        Parameters
        ----------
        name : str
            The signal, as for :meth:`signal`.
        t_start, t_end : float, optional
            The window, s: the samples with ``t_start <= t < t_end`` (default
            the whole run).
        """
        x = self._sig(name, t_start, t_end)
        return float(x.max() - x.min())

    def max_abs(self, name: str, t_start=None, t_end=None) -> float:
        """max ``|x|`` of a signal over samples with t_start <= t < t_end.

        Parameters
        ----------
        name : str
            The signal, as for :meth:`signal`.
        t_start, t_end : float, optional
            The window, s: the samples with ``t_start <= t < t_end`` (default
            the whole run).
        """
        return float(np.abs(self._sig(name, t_start, t_end)).max())

    def stuck_fraction(self, t_start=None, t_end=None) -> float:
        """Fraction of the (kept) steps in [t_start, t_end) that the law spent stuck.

        Parameters
        ----------
        t_start, t_end : float, optional
            The window, s: the steps with ``t_start <= t < t_end`` (default the
            whole run).
        """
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
        from toolkit.plotting import figures  # matplotlib: loaded when a figure is drawn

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
            figures.trace(a, self.t, self.signal(nm) * f, lw=0.8)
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
        import control as ct  # python-control: loaded when a conversion is asked for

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


@keywords
@dataclass(repr=False)
class WindowSummary(_WindowStatistics):
    """Window statistics of one run, computed inside the compiled loop: what
    :func:`toolkit.simulation.simulator.simulate` returns with ``record="window"`` (no
    time series is stored).

    The figures are those of the full trace over the same samples (the trace's
    :meth:`SimulationResult.max_abs`, :meth:`~SimulationResult.peak_to_peak` and
    :meth:`~SimulationResult.stuck_fraction` give the same numbers), as floats.

    Parameters
    ----------
    names, minimum, maximum, stuck_fraction, longest_stuck, t_start, t_end, dt, n_steps
        The attributes of the same names.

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


@keywords
@dataclass(repr=False)
class BatchSummary(_WindowStatistics):
    """Window statistics of a batch, one entry per case, without time series.

    Parameters
    ----------
    names, minimum, maximum, stuck_fraction, longest_stuck, t_start, t_end
        The attributes of the same names.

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
        """The statistics of case ``c`` as a :class:`WindowSummary`.

        Parameters
        ----------
        c : int
            Case number.
        dt : float
            Step of the runs, s.
        n_steps : int
            Steps of each run.

        Returns
        -------
        WindowSummary
        """
        return WindowSummary(
            names=self.names, minimum={k: float(v[c]) for k, v in self.minimum.items()},
            maximum={k: float(v[c]) for k, v in self.maximum.items()},
            stuck_fraction=float(self.stuck_fraction[c]),
            longest_stuck=float(self.longest_stuck[c]), t_start=self.t_start,
            t_end=self.t_end, dt=float(dt), n_steps=int(n_steps))


@keywords
def batch_summary(names, *, stats, infos, window: slice, dt: float) -> BatchSummary:
    """The :class:`BatchSummary` of the compiled loop's window statistics.

    Parameters
    ----------
    names : sequence of str
        The signals: the plant outputs, then :data:`EXTRA_SIGNALS`.
    stats : sequence of ndarray
        One (len(names), 2) array of minima and maxima per case.
    infos : sequence of ndarray
        The loop's counters per case (:mod:`toolkit.simulation.kernel`).
    window : slice
        The reported steps summarised (:func:`window_steps`).
    dt : float
        The reporting step, s.

    Returns
    -------
    BatchSummary
    """
    st = np.stack(stats)  # (cases, signals, 2)
    counts = np.array([info[3] for info in infos], dtype=float)
    lo, hi = window.start, window.stop
    return BatchSummary(names=tuple(names),
                        minimum={nm: st[:, k, 0].copy() for k, nm in enumerate(names)},
                        maximum={nm: st[:, k, 1].copy() for k, nm in enumerate(names)},
                        stuck_fraction=counts / (hi - lo),
                        longest_stuck=np.array([info[4] for info in infos]) * dt,
                        t_start=float(lo * dt), t_end=float((hi - 1) * dt + dt))

