"""The results of the limit-cycle analyses: the cycle, its orbit, the critical rate.

:class:`LimitCycle` is what :func:`~toolkit.analysis.limitcycle.predict_limit_cycle`
returns, by either method; :class:`Orbit` is one period of an exact cycle;
:class:`CriticalRate` is what :func:`~toolkit.analysis.limitcycle.critical_rate`
returns. Frequencies are in Hz (``frequency``), angular frequencies in rad/s
(``omega``).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from enum import StrEnum

import numpy as np

from toolkit.analysis.describing import biased_coulomb, coulomb_bias_df, dc_bias, loop_response
from toolkit.core import checks as check
from toolkit.core import summary as _summary
from toolkit.core.signature import keywords

__all__ = ["Motion", "Orbit", "LimitCycle", "CriticalRate"]


# the signature numpydoc reads for an enum is Enum's functional API (value, names,
# module, ...), not parameters of this class: its members are looked up by value
class Motion(StrEnum):  # numpydoc ignore=PR01
    """What the hybrid flow does from the start (``LimitCycle.motion``, exact method).

    A ``str`` enum: each member compares equal to its value (``Motion.CYCLE ==
    "cycle"``).
    """

    #: a stable periodic orbit attracts
    CYCLE = "cycle"
    #: it keeps sticking and slipping (or switching) but no stable orbit of at most 12
    #: events was found: an unstable orbit, a long period or chaos
    IRREGULAR = "irregular"
    #: a slip never returns to zero velocity (steady sliding, or a ramping velocity)
    SLIDING = "sliding"
    #: the velocity stays at zero
    STUCK = "stuck"
    #: outside what the method covers, or a non-transversal switching; the reason says
    UNDECIDED = "undecided"
    #: not computed (``method="df"``)
    NONE = ""


@keywords
@dataclass(repr=False)
class Orbit(_summary.Summary):
    """One period of an exact limit cycle, sampled densely.

    Parameters
    ----------
    t, states, outputs, friction, stuck
        The attributes of the same names.

    Attributes
    ----------
    t : ndarray
        Time from the start of the cycle, s.
    states : ndarray, shape (len(t), n)
        Plant state along the cycle.
    outputs : dict of str to ndarray
        Every named output of the plant along the cycle (its own unit).
    friction : ndarray
        Friction torque T along the cycle, N m (or the plant's friction unit).
    stuck : ndarray of bool
        True where the velocity is held at zero.
    """

    t: np.ndarray
    states: np.ndarray
    outputs: dict
    friction: np.ndarray
    stuck: np.ndarray

    def __getitem__(self, name):
        return self.outputs[name]

    def _summary(self):
        period = float(self.t[-1] - self.t[0]) if self.t.size else math.nan
        rows = [("period", period, "s"), ("samples", int(self.t.size), ""),
                ("stuck fraction", float(np.mean(self.stuck)) if self.stuck.size else None,
                 "%"), ("states", int(self.states.shape[1]) if self.states.ndim == 2 else 0, "")]
        rows += [(f"p-p {nm}", float(np.ptp(y)), _summary.signal_unit(nm))
                 for nm, y in self.outputs.items()]
        return "Orbit: one period of an exact limit cycle", rows


@keywords
@dataclass(repr=False)
class LimitCycle(_summary.Summary):
    """A predicted friction limit cycle, or the verdict that there is none.

    Parameters
    ----------
    exists, period, frequency, omega, amplitude, peak_to_peak, stuck_fraction, stable
        The attributes of the same names.
    method, reason, intersections, orbit, multipliers, events_per_period, drift
        The attributes of the same names.
    sliding_velocity, sliding_stable, motion, notes, name
        The attributes of the same names.
    _df
        The describing-function analysis its plots draw (None unless ``method="df"``).

    Attributes
    ----------
    exists : bool
        True when a limit cycle was found (for ``"df"``: a stable intersection).
    period : float
        Period, s (NaN when there is no cycle).
    frequency : float
        Frequency 1 / period, Hz.
    omega : float
        Angular frequency 2 pi / period, rad/s.
    amplitude : float
        Velocity amplitude (half the peak-to-peak velocity; for ``"df"`` the amplitude
        of the fundamental), in the velocity's unit.
    peak_to_peak : dict of str to float
        Every named output to its peak-to-peak value over one cycle. Outputs that drift
        (absolute angles of a tracking axis) are detrended first: see ``drift``.
    stuck_fraction : float
        Fraction of the period spent stuck (``"exact"`` only; NaN for ``"df"``).
    stable : bool or None
        Orbit stability: all non-trivial return-map multipliers inside the unit circle
        (``"exact"``), or the Loeb criterion (``"df"``). None when undecided.
    method : str
        ``"exact"`` or ``"df"``.
    reason : str
        Why there is no cycle, or what the method assumed.
    intersections : list of dict
        ``"df"``: every harmonic-balance solution, with ``amplitude``, ``frequency``
        (Hz), ``omega`` (rad/s), ``bias`` and ``stable``.
    orbit : Orbit or None
        ``"exact"``: one period of the cycle.
    multipliers : ndarray
        ``"exact"``: eigenvalues of the return map's Jacobian, largest first.
    events_per_period : int
        ``"exact"``: zero-velocity events (ends of slip phases) in one period.
    drift : dict of str to float
        Outputs that ramp along the invariant directions, to their mean rate (unit/s).
    sliding_velocity : float
        Velocity of steady sliding (the linear loop with ``T = -Tc sgn v``), NaN if no
        consistent sliding state exists.
    sliding_stable : bool
        Whether steady sliding exists and is locally stable (the linear loop is stable
        and the sliding velocity is not zero). Sliding and stick-slip may coexist.
    motion : Motion
        ``"exact"``: what the hybrid flow does from the start: ``Motion.CYCLE`` (a
        stable periodic orbit), ``IRREGULAR`` (it keeps sticking and slipping but no
        stable orbit of at most 12 events was found: an unstable orbit, a long period or
        chaos), ``SLIDING`` (a slip never returns to zero), ``STUCK`` or ``UNDECIDED``
        (outside the method, see ``reason``); ``Motion.NONE`` for ``"df"``.
    notes : tuple of str
        What the method assumed or chose, beside the verdict: the start of an
        autonomous loop, a switching relay, the Coulomb level used for stiction (df).
    name : str
        The loop's name, for titles: the model's, or the plant's own (``""`` when the
        plant has only python-control's generated ``sys[7]``).
    """

    exists: bool
    period: float = math.nan
    frequency: float = math.nan
    omega: float = math.nan
    amplitude: float = math.nan
    peak_to_peak: dict = field(default_factory=dict)
    stuck_fraction: float = math.nan
    stable: bool | None = None
    method: str = "exact"
    reason: str = ""
    intersections: list = field(default_factory=list)
    orbit: Orbit | None = None
    multipliers: np.ndarray = field(default_factory=lambda: np.zeros(0))
    events_per_period: int = 0
    drift: dict = field(default_factory=dict)
    sliding_velocity: float = math.nan
    sliding_stable: bool = False
    motion: Motion = Motion.NONE
    notes: tuple = ()
    name: str = ""
    _df: object = field(default=None, repr=False)

    def _summary(self):
        if self.exists:
            verdict = "stable limit cycle"
        elif self.method == "exact" and self.motion != Motion.NONE:
            verdict = f"no limit cycle ({self.motion.value})"
        else:
            verdict = "no limit cycle"
        rows = [("period", self.period, "s"), ("angular frequency", self.omega, "rad/s"),
                ("velocity amplitude", self.amplitude, _summary.PLANT_UNITS)]
        if self.method == "exact":
            rows += [("stuck fraction", self.stuck_fraction, "%"),
                     ("events per period", self.events_per_period, ""),
                     ("largest multiplier", float(np.abs(self.multipliers).max())
                      if self.multipliers.size else None, "1")]
        else:
            rows.append(("intersections", len(self.intersections), ""))
        rows.append(("steady sliding stable", self.sliding_stable, ""))
        rows += [(f"p-p {nm}", v, _summary.signal_unit(nm))
                 for nm, v in list(self.peak_to_peak.items())[:4]]
        rows.append(("reason" if not self.exists else "note", self.reason, ""))
        of = f" of {self.name}" if self.name else ""
        return f"LimitCycle ({self.method}){of}: {verdict}", rows

    def plot(self, outputs=("velocity",), ax=None):
        """Draw the cycle; returns a ``matplotlib.figure.Figure``.

        ``"exact"``: the named outputs over one period, one axes each (the telescope
        model's angles in mdeg and rates in mdeg/s, the rest in the plant's units).
        ``"df"``: the Nyquist curve ``H(j w)`` of the loop from friction to velocity and
        the locus ``-1/N(A)`` of the describing function, zoomed on where they meet;
        each intersection is marked, filled when stable (Loeb), with its amplitude and
        frequency. ``ax``: an axes (a sequence, one per output) to draw on instead.

        Parameters
        ----------
        outputs : str or sequence of str
            The outputs drawn over one period, ``"exact"`` only (default the
            velocity).
        ax : matplotlib.axes.Axes or sequence of them, optional
            Axes to draw on, one per output (default a new figure).
        """
        from toolkit.plotting import figures  # matplotlib: loaded when a figure is drawn

        if self.method == "df":
            return self._plot_df(ax)
        if self.orbit is None:
            raise check.ParameterError(
                "self", f"plot: no orbit to draw ({self.reason or self.motion.value})")
        names = [outputs] if isinstance(outputs, str) else list(outputs)
        for nm in names:
            if nm not in self.orbit.outputs:
                raise check.ParameterError(
                    "outputs", f"outputs must name outputs of the plant, got {nm!r}; "
                               f"allowed: {', '.join(self.orbit.outputs)}")
        fig, axes = figures.result_axes(ax, len(names), height=1.8)
        for a, nm in zip(axes, names, strict=False):
            size, unit = figures.signal_scale(nm)
            a.plot(self.orbit.t, self.orbit.outputs[nm] / size, label=nm)
            a.set_ylabel(f"{nm.replace('_', ' ')}\n[{unit}]")
        axes[-1].set_xlabel("time in cycle [s]")
        of = f" of {self.name}" if self.name else ""
        return figures.titled(fig, f"Exact limit cycle{of}: period {self.period:.4g} s, "
                                   f"{self.events_per_period} stick-slips, stuck "
                                   f"{100 * self.stuck_fraction:.3g} %", ax)

    def describing_function_response(self):
        """The ``"df"`` analysis as python-control's ``DescribingFunctionResponse``
        (Nyquist response of the loop and the describing function over the amplitudes
        drawn), for ``control.describing_function_plot`` and its ``ControlPlot``."""
        if self._df is None:
            raise check.ParameterError(
                "self", "describing_function_response needs a result of method='df'")
        import control as ct  # heavy: the predictions themselves never need it

        from toolkit.friction import CoulombFriction  # its element imports python-control

        d = self._df
        omega = d["omega"]
        if "H_sampled" in d:  # a sampled loop: its response on z = exp(j w Ts), as data
            omega = d["omega_sampled"]
            H = ct.frd(d["H_sampled"], omega, name=self.name or "friction loop")
        else:
            H = ct.ss(d["A"], d["b"][:, None], d["c"][None, :], np.zeros((1, 1)),
                      name=self.name or "friction loop")
        nl = (biased_coulomb(d["Tc"], v_e0=d["v_e0"], h0=d["h0"]) if d["biased"]
              else CoulombFriction(d["Tc"]))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return ct.describing_function_response(H, nl, d["amps"], omega=omega,
                                                   refine=False)

    def _df_curves(self):
        """``H(j w)`` over the frequencies drawn, the amplitudes and ``-1/N`` at each."""
        d = self._df
        if "H_sampled" in d:  # a sampled loop: the curve the prediction computed
            H = np.asarray(d["H_sampled"])
        else:
            w = np.asarray(d["omega"], dtype=float)
            w = np.geomspace(w.min(), w.max(), max(w.size, 4000))  # smooth at resonances
            H = loop_response(d["A"], d["b"], d["c"], omega=w)
        N = np.array([coulomb_bias_df(a, dc_bias(a, Tc=d["Tc"], v_e0=d["v_e0"], h0=d["h0"]),
                                      Tc=d["Tc"])[0] for a in d["amps"]])
        return H, d["amps"], -1.0 / N

    def _plot_df(self, ax):
        from toolkit.plotting import figures  # matplotlib: loaded when a figure is drawn

        d = self._df
        H, amps, locus = self._df_curves()
        fig, (a,) = figures.result_axes(ax, 1, height=3.6)
        a.axhline(0.0, color="0.6", lw=0.5)
        a.axvline(0.0, color="0.6", lw=0.5)
        a.plot(H.real, H.imag, color="C0", lw=1.3, label=r"Nyquist curve $H(j\omega)$, "
                                                          r"$\omega > 0$")
        a.plot(H.real, -H.imag, color="C0", lw=0.7, ls=":", label=r"$\omega < 0$")
        a.plot(locus.real, np.zeros_like(locus.real), color="C1", lw=2.5, alpha=0.8,
               label=f"$-1/N(A)$, A = {amps[0]:.3g} to {amps[-1]:.3g}")
        pts = []
        # unstable ones first and larger: a stable one at the same point stays visible
        for x in sorted(self.intersections, key=lambda x: bool(x["stable"])):
            p = (complex(x["response"]) if "response" in x else
                 complex(loop_response(d["A"], d["b"], d["c"], omega=np.array([x["omega"]]))[0]))
            pts.append(p)
            st = bool(x["stable"])
            a.plot([p.real], [p.imag], "o", ms=7 if st else 11, color="C3",
                   mfc="C3" if st else "white", zorder=3,
                   label=f"{'stable' if st else 'unstable'}: A = {x['amplitude']:.3g}, "
                         f"{x['frequency']:.3g} Hz")
        R = _zoom_radius(H, pts)
        a.set_xlim(-2.5 * R, 1.0 * R)
        a.set_ylim(-1.5 * R, 1.5 * R)
        a.set_xlabel(r"Re $H(j\omega)$ [velocity per unit friction, plant units]")
        a.set_ylabel(r"Im $H(j\omega)$ [plant units]")
        a.legend(fontsize=7.5, loc="upper left", framealpha=0.9)
        verdict = (f"limit cycle of amplitude {self.amplitude:.3g} at "
                   f"{self.frequency:.3g} Hz" if self.exists else
                   "no stable intersection: no limit cycle")
        name = self.name or "the friction loop"
        return figures.titled(fig, f"Describing function of {name}: Nyquist curve and "
                                   f"-1/N locus\n{verdict}", ax)


def _zoom_radius(H, points) -> float:
    """Half-width of the window on the Nyquist plane that shows where the curve meets
    the -1/N locus: the farthest intersection, else the farthest crossing of the
    negative real axis, else the median distance of the curve from the origin."""
    if points:
        return max(abs(p) for p in points)
    im = H.imag
    cross = np.flatnonzero((np.sign(im[:-1]) * np.sign(im[1:]) < 0) & (H.real[:-1] < 0))
    if cross.size:
        return float(np.max(np.abs(H.real[cross])))
    r = np.abs(H[np.isfinite(H)])
    return float(np.median(r)) if r.size and np.median(r) > 0 else 1.0


@keywords
@dataclass(repr=False)
class CriticalRate(_summary.Summary):
    """The tracking rate below which a friction limit cycle appears.

    Parameters
    ----------
    rate, lower, upper, method, evaluations, sliding_stable, reason
        The attributes of the same names.

    Attributes
    ----------
    rate : float
        Boundary found by bisection, in the rate input's unit (rad/s); NaN if undecided.
    lower, upper : float
        Final bracket: a stable limit cycle at ``lower``, none at ``upper``.
    method : str
        Prediction method used (``"exact"`` or ``"df"``).
    evaluations : list of tuple
        (rate, exists) for every rate tried.
    sliding_stable : bool
        Whether steady sliding is locally stable at ``lower`` too (coexistence).
    reason : str
        What the boundary means, or why it is undecided.
    """

    rate: float
    lower: float
    upper: float
    method: str
    evaluations: list
    sliding_stable: bool
    reason: str = ""

    def _summary(self):
        rate = _summary.show(self.rate, unit="mdeg/s")
        return (f"CriticalRate ({self.method}): stick-slip below {rate} mdeg/s",
                [("rate", self.rate, "mdeg/s"), ("lower", self.lower, "mdeg/s"),
                 ("upper", self.upper, "mdeg/s"), ("evaluations", len(self.evaluations), ""),
                 ("sliding stable at lower", self.sliding_stable, ""),
                 ("meaning", self.reason, "")])

