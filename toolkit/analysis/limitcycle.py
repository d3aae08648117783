"""Friction limit cycles of a linear loop: exact stick-slip orbits and describing functions.

Two predictions of the cycle a dry-friction law drives in a linear loop whose exogenous
inputs are held constant (a telescope tracking at a constant rate, a positioning loop
at a fixed set-point):

- :func:`predict_limit_cycle` with ``method="exact"``: the periodic orbit of the
  piecewise-linear system (slip with ``T = -Tc sgn v``, stick with the friction
  balancing the applied torque up to ``Ts``), found by shooting on the return map at
  zero-velocity events, with matrix exponentials and root-finding for the event times;
- ``method="df"``: harmonic balance with the describing function of Coulomb friction,
  the tracking rate entering as a bias (bias-plus-sinusoid describing function);
- :func:`critical_rate`: the tracking rate below which stick-slip appears.

The plant follows the toolkit's convention (docs/conventions.md): a continuous
``control.StateSpace`` with an input named ``friction`` (the friction torque T) and an
output named ``velocity`` (the rate v the law reads); every other input is exogenous.

References
----------
.. [1] W. Gawronski and B. Parvin, "Radiotelescope low rate tracking using dither",
   JPL / AIAA 1997: eq. 1a-1b (friction law), eq. 3 (stiction Ts = a Tc), eq. 4
   (plant), eq. 5-7 (stick torque; its continuous form is used here).
.. [2] A. Gelb and W. E. Vander Velde, "Multiple-Input Describing Functions and
   Nonlinear System Design", McGraw-Hill 1968: sinusoidal and bias-plus-sinusoid
   describing functions, the Loeb stability criterion.
.. [3] H. Olsson and K. J. Astrom, "Friction generated limit cycles", IEEE TCST 9(4),
   2001: stick-slip orbits of friction loops computed from the hybrid flow.
"""

from __future__ import annotations

import contextlib
import contextvars
import math
import warnings
from dataclasses import dataclass, field
from enum import StrEnum

import numpy as np

from toolkit.analysis.orbit import HybridLoop, Loop, PhaseEnd, balance, sample_segment
from toolkit.core import checks as check
from toolkit.core import summary as _summary
from toolkit.core.roots import brentq
from toolkit.core.threads import single_blas
from toolkit.friction import bias_describing_function
from toolkit.linear.freqresp import frequency_response
from toolkit.linear.plant import PlantMatrices, check_plant, plant_of

__all__ = ["Motion", "LimitCycle", "Orbit", "CriticalRate", "SimulatedCycle", "predict_limit_cycle",
           "critical_rate", "compare_with_simulation"]

_ZERO_TOL = 1e-9  # relative size below which an eigenvalue of A counts as zero
_KMAX = 12  # longest cycle searched, in zero-velocity events per period
#: a repeat of the zero-velocity states within this fraction of their scale starts an
#: early shooting (the detection proper wants 1e-6): its cycle is kept when it is stable
#: and the next period of the plain iteration approaches it by at least half the way its
#: largest multiplier says; on the GBT model at 0.3 mdeg/s (multiplier -0.586) this saves
#: about 13 periods of plain iteration
_EARLY_SHOT = 1e-3
_EARLY_ITERATIONS = 6  #: Newton steps an early shooting may take (quadratic near a cycle)
_EARLY_TRIES = 2  #: early shootings per analysis, at most
_NO_BALANCE = False
#: default number of samples of an exact orbit (predict_limit_cycle's ``samples``)
ORBIT_SAMPLES = 40000


# ----------------------------------------------------------------------------- results
class Motion(StrEnum):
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


@dataclass(repr=False)
class Orbit(_summary.Summary):
    """One period of an exact limit cycle, sampled densely.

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


@dataclass(repr=False)
class LimitCycle(_summary.Summary):
    """A predicted friction limit cycle, or the verdict that there is none.

    Attributes
    ----------
    exists : bool
        True when a limit cycle was found (for ``"df"``: a stable intersection).
    period : float
        Period, s (NaN when there is no cycle).
    frequency : float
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
        ``"df"``: every harmonic-balance solution, with ``amplitude``, ``frequency``,
        ``bias`` and ``stable``.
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
        rows = [("period", self.period, "s"), ("angular frequency", self.frequency, "rad/s"),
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
        """
        from toolkit.plotting import figures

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
        import control as ct

        from toolkit.friction import CoulombFriction

        d = self._df
        H = ct.ss(d["A"], d["b"][:, None], d["c"][None, :], np.zeros((1, 1)),
                  name=self.name or "friction loop")
        nl = (_biased_coulomb(d["Tc"], d["v_e0"], d["h0"]) if d["biased"]
              else CoulombFriction(d["Tc"]))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return ct.describing_function_response(H, nl, d["amps"], omega=d["omega"],
                                                   refine=False)

    def _df_curves(self):
        """``H(j w)`` over the frequencies drawn, the amplitudes and ``-1/N`` at each."""
        d = self._df
        w = np.asarray(d["omega"], dtype=float)
        w = np.geomspace(w.min(), w.max(), max(w.size, 4000))  # smooth at resonances
        H = _freqresp(d["A"], d["b"], d["c"], w)
        N = np.array([_coulomb_bias_df(a, _dc_bias(a, d["Tc"], d["v_e0"], d["h0"]),
                                       d["Tc"])[0] for a in d["amps"]])
        return H, d["amps"], -1.0 / N

    def _plot_df(self, ax):
        from toolkit.plotting import figures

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
            p = complex(_freqresp(d["A"], d["b"], d["c"], np.array([x["frequency"]]))[0])
            pts.append(p)
            st = bool(x["stable"])
            a.plot([p.real], [p.imag], "o", ms=7 if st else 11, color="C3",
                   mfc="C3" if st else "white", zorder=3,
                   label=f"{'stable' if st else 'unstable'}: A = {x['amplitude']:.3g}, "
                         f"{x['frequency'] / (2 * math.pi):.3g} Hz")
        R = _zoom_radius(H, pts)
        a.set_xlim(-2.5 * R, 1.0 * R)
        a.set_ylim(-1.5 * R, 1.5 * R)
        a.set_xlabel(r"Re $H(j\omega)$ [velocity per unit friction, plant units]")
        a.set_ylabel(r"Im $H(j\omega)$ [plant units]")
        a.legend(fontsize=7.5, loc="upper left", framealpha=0.9)
        verdict = (f"limit cycle of amplitude {self.amplitude:.3g} at "
                   f"{self.frequency / (2 * math.pi):.3g} Hz" if self.exists else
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


@dataclass(repr=False)
class CriticalRate(_summary.Summary):
    """The tracking rate below which a friction limit cycle appears.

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
        rate = _summary.show(self.rate, "mdeg/s")
        return (f"CriticalRate ({self.method}): stick-slip below {rate} mdeg/s",
                [("rate", self.rate, "mdeg/s"), ("lower", self.lower, "mdeg/s"),
                 ("upper", self.upper, "mdeg/s"), ("evaluations", len(self.evaluations), ""),
                 ("sliding stable at lower", self.sliding_stable, ""),
                 ("meaning", self.reason, "")])


# ------------------------------------------------------------------------ the boundary
def _model_parts(plant, friction):
    """(plant, friction), taken from a model with ``.plant`` and ``.friction`` if needed."""
    if friction is None:
        if hasattr(plant, "plant") and hasattr(plant, "friction"):
            return plant_of(plant), plant.friction
        raise check.ParameterTypeError(
            "friction", "friction is required unless plant is a model with .plant and "
                        ".friction (toolkit.models.telescope.gbt())")
    return plant, friction


def _friction_levels(friction):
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


#: the loops split by :func:`_loop_from_plant` inside :func:`shared_loops`: a list of
#: (plant, inputs, loop), or None outside
_SHARED_LOOPS: contextvars.ContextVar = contextvars.ContextVar("shared_loops", default=None)


@contextlib.contextmanager
def shared_loops():
    """Within the block, a plant (the same object) with the same inputs is checked and
    split for the friction law once, however many analyses read it.

    :func:`toolkit.design.selection.select_dither` runs its rate check and its no-dither
    analysis in one such block; outside, every call splits its plant afresh (a plant's
    matrices may change between calls).
    """
    token = _SHARED_LOOPS.set([])
    try:
        yield
    finally:
        _SHARED_LOOPS.reset(token)


def _loop_from_plant(plant, inputs):
    """Check the plant against the convention and split it for the friction law (once
    per plant and inputs inside :func:`shared_loops`).

    The realisation is balanced first (a diagonal state scaling in powers of two,
    :func:`toolkit.analysis.orbit.balance`), and every threshold below is relative to a scale
    that the same transfer function has in any realisation (the spectral radius of A)
    or to the rounding noise of the quantity tested, so that the verdicts do not depend
    on the state coordinates.
    """
    shared = _SHARED_LOOPS.get()
    if shared is None:
        return _split_loop(plant, inputs)
    for p, i, loop in shared:
        if p is plant and i == inputs:
            return loop
    loop = _split_loop(plant, inputs)
    shared.append((plant, None if inputs is None else dict(inputs), loop))
    return loop


def _split_loop(plant, inputs):
    """:func:`_loop_from_plant` itself."""
    pm = check_plant(plant, "plant")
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
            raise check.ParameterError(
                "inputs", f"inputs has unknown key {k!r}; allowed: {allowed}")
        u[ins.index(k)] = check.real_scalar(f"inputs[{k!r}]", val)
    if "rate" in inputs and u[ins.index("rate")] <= 0.0:
        raise check.ParameterError(
            "inputs", f"inputs['rate'] must be > 0 (a tracking rate; the mirror image "
                      f"covers negative rates), got {inputs['rate']!r}")
    c = C[i_v]
    if _relative_degree(A, B[:, i_f], c) > A.shape[0]:
        raise check.ParameterError(
            "plant", "plant has no relative degree from friction to velocity: every "
                     "Markov parameter C_v A^k B_f is zero, so the friction never reaches "
                     "the velocity it reads (a zero transfer function)")
    N0, lam, rho = _invariant_directions(A, c)
    nz = lam[np.abs(lam) > _ZERO_TOL * rho]
    if nz.size and nz.real.max() > 1e-9 * rho:
        worst = nz[np.argmax(nz.real)]
        raise check.ParameterError(
            "plant", f"plant: the linear loop (friction removed) is unstable, "
                     f"eigenvalue {worst:.6g} of A has positive real part")
    return Loop(A, B, C, D, ins, outs, i_f, i_v, u, N0, t)


#: largest ratio of an input's share of the steady state to the friction's share that
#: a prediction accepts: 1e-6 / (double-precision epsilon), about 4.5e9, so that the
#: friction's part of the state stays a million roundings above the rounding of the
#: state (assumed: the event searches and Newton steps lose a few digits each)
_MAX_DRIVE_RATIO = 1e-6 / float(np.finfo(float).eps)


#: range of the friction's share of the steady state (``|c|max |x_f|max``, the velocity
#: scale of the balanced state that ``Tc`` alone moves) in which a prediction keeps its
#: digits. Measured on the two-mass example scaled by powers of ten: the exact period is
#: the same to 4 digits from 1e-300 up to 3e12, and drifts beyond 3e13 (event searches
#: with absolute tolerances); 1e9 keeps a factor 1000 of margin, 1e-200 keeps clear of
#: subnormal numbers. The GBT-like model at 0.3 mdeg/s has 1.0e-3.
_FRICTION_SCALE = (1e-200, 1e9)


def check_friction_resolved(plant, friction=None, inputs=None) -> None:
    """Refuse constant inputs that drive ``plant`` so hard that ``friction`` is lost in
    rounding (the rule of :func:`predict_limit_cycle`; see :data:`_MAX_DRIVE_RATIO`).

    Raises
    ------
    ParameterError
        ``parameter="inputs['NAME']"`` for the input that drives the loop hardest, with
        the ratio and the largest value accepted. A plant that the exact method cannot
        split (no friction-to-velocity path, an unstable loop) raises its own
        ParameterError.
    """
    plant, friction = _model_parts(plant, friction)
    Tc, _ = _friction_levels(friction)
    _check_friction_resolved(_loop_from_plant(plant, inputs), Tc)


def _check_friction_resolved(loop, Tc: float) -> None:
    """Refuse exogenous inputs so large that the friction is lost in rounding.

    The steady state of the loop is linear in its drives: ``x_k u_k`` from each
    exogenous input and ``x_f`` from the Coulomb friction ``Tc``. When an input's share
    exceeds the friction's by more than :data:`_MAX_DRIVE_RATIO`, the events that decide
    stick and slip (``v = 0``, ``|Td| = Ts``) are differences of numbers equal to within
    rounding, and any verdict would be noise; the input is refused (ParameterError
    naming it, with the ratio and the largest value accepted). Loops whose friction or
    input has no steady state (it drives an integrator) are left to the methods.
    """
    try:
        xf, _ = loop.steady_ramp(Tc * loop.b)
    except np.linalg.LinAlgError:
        return
    # max-norms: a 2-norm squares its entries, which underflows for Tc ~ 1e-300
    cn = float(np.abs(loop.c).max(initial=0.0))
    friction_share = cn * float(np.abs(xf).max(initial=0.0))
    lo, hi = _FRICTION_SCALE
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
    if worst is None or worst[0] <= _MAX_DRIVE_RATIO:
        return
    ratio, name, u, per_unit = worst
    limit = _MAX_DRIVE_RATIO * friction_share / per_unit
    raise check.ParameterError(
        f"inputs[{name!r}]",
        f"inputs[{name!r}] = {u!r} drives the loop's steady state {ratio:.3g} times more "
        f"than the Coulomb friction Tc = {Tc:.6g} N m, beyond {_MAX_DRIVE_RATIO:.3g} "
        f"(1e-6 / machine epsilon): the friction is lost in rounding and no stick or slip "
        f"event can be decided; |inputs[{name!r}]| must be <= {limit:.4g}")


def _invariant_directions(A, c):
    """Orthonormal basis of the directions d with ``A d = 0`` and ``c d = 0``.

    Shifting the state along such a direction changes neither the flow nor the velocity:
    the absolute angles of a tracking axis, which ramp. Zero eigenvalues are those below
    ``_ZERO_TOL`` times the spectral radius; their eigenvectors are the right singular
    vectors of A for its smallest singular values. Returns ``(N0, eigenvalues, rho)``.

    Raises
    ------
    ValueError
        For a zero eigenvalue with fewer eigenvectors than its multiplicity (a chain of
        integrators, e.g. a double integrator of the torque).
    """
    n = A.shape[0]
    lam = np.linalg.eigvals(A)
    rho = float(np.abs(lam).max(initial=0.0)) or 1.0
    n_zero = int(np.sum(np.abs(lam) <= _ZERO_TOL * rho))
    if n_zero == 0:
        return np.zeros((n, 0)), lam, rho
    _, sv, Vh = np.linalg.svd(A)
    small = sv[n - n_zero:]
    if small.max() > 1e-6 * sv[0]:
        raise check.ParameterError(
            "plant",
            f"plant: A has a zero eigenvalue of multiplicity {n_zero} (|eigenvalue| <= "
            f"{_ZERO_TOL:g} x spectral radius {rho:.6g}) but only "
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


def _sliding(loop, Tc):
    """Steady sliding velocity (consistent sign) and its local stability."""
    for s in (1, -1):
        try:
            x, _ = loop.steady_ramp(loop.g - s * Tc * loop.b)
        except np.linalg.LinAlgError:
            return math.nan, False
        v = loop.velocity(x)
        if s * v > 1e-9 * (np.linalg.norm(loop.c) * np.linalg.norm(x) + abs(loop.dv)):
            lam = np.linalg.eigvals(loop.A)
            rho = np.abs(lam).max(initial=0.0)
            nz = lam[np.abs(lam) > _ZERO_TOL * rho]
            stable = bool(nz.size == 0 or nz.real.max() < 0)
            # a zero eigenvalue the velocity sees (not an invariant direction) is not
            # asymptotically stable either
            return v, stable and int(np.sum(np.abs(lam) <= _ZERO_TOL * rho)) == loop.N0.shape[1]
    return math.nan, False


# ----------------------------------------------------------------------- exact method
def _reduced_basis(loop):
    """Orthonormal coordinates on the section v = 0, modulo the invariant directions."""
    n = loop.n
    c = loop.c / np.linalg.norm(loop.c)
    K = np.column_stack([c[:, None], loop.N0]) if loop.N0.size else c[:, None]
    Q, _ = np.linalg.qr(np.column_stack([K, np.eye(n)]))
    U = Q[:, K.shape[1]:n]
    xc = -loop.dv * loop.c / (loop.c @ loop.c)
    return U, xc


def _friction_gain_class(loop):
    """+1, 0 or -1: the sign of ``C_v B_f`` (the first Markov parameter from friction to
    velocity), 0 when it is rounding noise (relative degree above one)."""
    cb = loop.cb
    noise = float(np.abs(loop.c) @ np.abs(loop.b))
    if noise == 0.0 or abs(cb) <= 1e-12 * noise:
        return 0
    return 1 if cb > 0 else -1


def _relative_degree(A, b, c):
    """Relative degree from friction to velocity: the first Markov parameter
    ``c A^(r-1) b`` above its rounding noise (``n + 1`` for a zero transfer function)."""
    y = np.array(b, dtype=float)
    for r in range(1, A.shape[0] + 1):
        if abs(c @ y) > 1e-12 * (np.abs(c) @ np.abs(y)):
            return r
        y = A @ y
    return A.shape[0] + 1


def _df_start(loop, Tc, Ts):
    """Start of an autonomous loop on the describing function's cycle, or None.

    The state of the harmonic-balance oscillation ``v = a sin(w t)``,
    ``T = -N_A a sin(w t)`` at its upward zero crossing: ``x0 = Im((j w I - A)^{-1}
    B_f (-N_A a))``, on the section ``v = 0`` (``C_v x0 = Im(-H(j w) N_A a) = 0``). The
    intersection chosen is the stable one of largest amplitude, else the largest.
    Returns ``(x0, amplitude, frequency)`` or None when harmonic balance has no solution.
    """
    df = _predict_df(loop, Tc, Ts, None)
    inter = df.intersections
    if not inter:
        return None
    stable = [d for d in inter if d["stable"]]
    best = max(stable or inter, key=lambda d: d["amplitude"])
    a, w = best["amplitude"], best["frequency"]
    NA = _coulomb_bias_df(a, 0.0, Tc)[0]
    X = np.linalg.solve(1j * w * np.eye(loop.n) - loop.A, loop.b.astype(complex))
    x0 = np.imag(X * (-NA * a))
    return x0 - loop.c * (loop.velocity(x0) / (loop.c @ loop.c)), a, w


def _predict_exact(loop, Tc, Ts, x0, max_events, grid_step, max_phase_time, samples,
                   band=0.0, jacobian="exact"):
    gain = _friction_gain_class(loop)
    v_sl, sl_stable = _sliding(loop, Tc)
    base = dict(method="exact", sliding_velocity=v_sl, sliding_stable=sl_stable)
    switching = gain <= 0
    notes = []
    if switching:
        r = _relative_degree(loop.A, loop.b, loop.c)
        what = (f"relative degree {r} from friction to velocity" if gain == 0 else
                "C_v B_f < 0 (the friction's first effect on the velocity it reads is to "
                "speed it up)")
        if Ts != Tc:
            return LimitCycle(False, motion=Motion.UNDECIDED, reason=(
                f"outside the exact method: with {what} the friction cannot hold the "
                f"velocity at zero, so stiction (Ts = {Ts:.6g} > Tc = {Tc:.6g}) has no "
                f"stick phase to act in; the exact method covers Coulomb-only relay "
                f"loops (Ts = Tc) of any relative degree and stick-slip loops of relative "
                f"degree one with C_v B_f > 0. Use method='df' (Coulomb level)"), **base)
        if band != 0.0:
            raise check.ParameterError(
                "band", f"band must be 0 for a loop with {what}: a slip cannot end in a "
                        f"band it crosses without sticking, got {band!r}")
        notes.append(f"switching relay ({what}): every zero crossing reverses the "
                     f"friction, nothing sticks")
    hyb = HybridLoop(loop, Tc, Ts, grid_step, max_phase_time, band, switching=switching)
    U, xc = _reduced_basis(loop)
    start = "the start x0"
    if x0 is None:
        x = np.zeros(loop.n)
        start = "rest (x = 0)"
        if loop.autonomous:
            found = _df_start(loop, Tc, Ts)
            if found is not None:
                x, a_df, w_df = found
                start = (f"the describing function's cycle (amplitude {a_df:.6g}, "
                         f"frequency {w_df:.6g} rad/s) at its upward zero crossing, since "
                         f"rest is an equilibrium of a loop without exogenous input")
            else:
                notes.append("rest is an equilibrium of this loop without exogenous input "
                             "and harmonic balance has no solution to start from")
            notes.append(f"started from {start}")
    else:
        x = x0
    end, x, segs = hyb.start(x)
    if end is not PhaseEnd.SECTION:
        motion, why = _why(end, v_sl, hyb, start, segs)
        return LimitCycle(False, reason=why, motion=motion, notes=tuple(notes), **base)
    prev = segs[-1].sign if segs else 0
    zs, prevs, kmax = [U.T @ x], [prev], _KMAX
    shot = {}  # the start and segments of the last shooting evaluation (one period)
    m = U.shape[1]
    # the shooting's period (events), the side of the section it starts from and the
    # state scale of its tolerances: set before each shooting
    k_found = prev0 = scale = None

    def events(z, k):
        """``k`` zero-velocity events from the reduced state ``z`` (on the side
        ``prev0``): ``(state on the section or None if a phase did not end there,
        segments, side of the last slip)``."""
        xx = xc + U @ z
        segs, pv = [], prev0
        for _ in range(k):
            end, xx, sg = hyb.advance(xx, pv)
            segs += sg
            if end is not PhaseEnd.SECTION:
                return None, segs, pv
            pv = sg[-1].sign
        return xx, segs, pv

    def gmap(z, with_jacobian=False, k=None, same_side=False):
        xx, segs, pv = events(z, k_found if k is None else k)
        if xx is None:
            return (None, None) if with_jacobian else None
        if same_side and pv != prev0:  # not back on the section's side it left
            return None
        if not with_jacobian:
            return U.T @ xx
        shot["z"], shot["segs"] = z, segs
        if jacobian == "fd":
            return U.T @ xx, jacobian_fd(z)
        return U.T @ xx, U.T @ hyb.jacobian(segs) @ U

    def jacobian_fd(z):
        """Return-map Jacobian by central differences (a check of the exact one)."""
        J = np.empty((m, m))
        dz = 1e-6 * scale
        for i in range(m):
            e = np.zeros(m)
            e[i] = dz
            gp, gm = gmap(z + e), gmap(z - e)
            if gp is None or gm is None:
                return None
            J[:, i] = (gp - gm) / (2 * dz)
        return J

    def newton(z, iterations=20, stable_only=False):
        """Newton on G^k(z) - z = 0 with the exact Jacobian of the return map;
        ``stable_only``: give up at once when the Jacobian at the start has a multiplier
        of modulus >= 1 (a cycle that could not attract)."""
        J, err = None, math.inf
        for _it in range(iterations):
            gz, J = gmap(z, with_jacobian=True)
            if gz is None or J is None or not np.all(np.isfinite(J)):
                return z, None, math.inf
            if stable_only and _it == 0 and np.abs(np.linalg.eigvals(J)).max() >= 1.0:
                return z, None, math.inf
            F = gz - z
            err = np.linalg.norm(F)
            if err <= 1e-11 * scale:
                break
            try:
                z = z - np.linalg.solve(J - np.eye(m), F)
            except np.linalg.LinAlgError:
                return z, None, math.inf
        return z, J, err

    def window_scale():
        return np.abs(np.array(zs[-(2 * kmax + 2):])).max() + 1e-300

    found = None  # the period (events) whose repeat met the detection's tolerance
    # a shot from a loose repeat awaiting its check; the (period, start) of every shot:
    # a period is shot for again only from a state far from where it was tried
    early, tried = None, []
    accepted = None  # an early shot that passed its check
    residuals = {}  # (event, k): the repeat's residual over k events, relative
    for _j in range(max_events):
        end, x, segs = hyb.advance(x, prev)
        if end is not PhaseEnd.SECTION:
            motion, why = _why(end, v_sl, hyb, start, segs)
            return LimitCycle(False, reason=why, motion=motion, notes=tuple(notes), **base)
        prev = segs[-1].sign
        zs.append(U.T @ x)
        prevs.append(prev)
        # a repeat is looked for from the second event on (not only once a window of
        # 2 kmax + 2 events has filled): from a start on an unstable cycle the rounding
        # errors grow by its multiplier every period and leave it within a few dozen
        # events, before such a window would fill
        if len(zs) <= 2:
            continue
        recent = np.array(zs[-(2 * kmax + 2):])
        tol = np.abs(recent).max() + np.ptp(recent, axis=0).max() + 1e-300
        loose, j = None, len(zs) - 1
        for k in range(1, min(kmax, len(zs) - 1) + 1):
            if prevs[-1] != prevs[-1 - k]:
                continue
            r = np.linalg.norm(zs[-1] - zs[-1 - k]) / tol
            residuals[j, k] = r
            if r <= 1e-6:
                found = k
                break
            # a loose repeat that has shrunk over the last period: the iterates
            # converge to a k-event cycle (a chance near-repeat of irregular motion
            # seldom shrinks)
            if (loose is None and r <= _EARLY_SHOT
                    and r < 0.9 * residuals.get((j - k, k), 0.0)):
                loose = k
        if found:
            break
        if early is not None and len(zs) - 1 == early["at"] + early["k"]:
            # the check of an early shot: one more period of the plain iteration has
            # brought the state closer to the cycle found, as its multipliers say
            d1 = np.linalg.norm(zs[-1] - early["z"])
            if prevs[-1] == early["prev0"] and d1 <= early["shrink"] * early["d0"]:
                accepted = early
                break
            early = None
        if (early is None and loose is not None and len(tried) < _EARLY_TRIES
                and all(np.linalg.norm(zs[-1] - zt) > 1e-2 * tol
                        for kt, zt in tried if kt == loose)):
            # a loose repeat: shoot for the cycle now, and keep it if the next period
            # of the plain iteration approaches it (else iterate on to the detection)
            tried.append((loose, zs[-1]))
            k_found, prev0, scale = loose, prevs[-1], window_scale()
            zz, JJ, ee = newton(zs[-1], iterations=_EARLY_ITERATIONS, stable_only=True)
            if JJ is not None and ee <= 1e-8 * scale:
                rho = float(np.abs(np.linalg.eigvals(JJ)).max(initial=0.0))
                d0 = float(np.linalg.norm(zs[-1] - zz))
                if rho < 1.0 and d0 <= 1e-2 * scale:
                    early = {"k": loose, "prev0": prevs[-1], "scale": scale, "z": zz,
                             "J": JJ, "err": ee, "at": len(zs) - 1, "d0": d0,
                             "shrink": 0.5 * (1.0 + rho)}
    if accepted is not None:
        k_found, prev0, scale = accepted["k"], accepted["prev0"], accepted["scale"]
        z, J, err = accepted["z"], accepted["J"], accepted["err"]
    else:
        k_found = found
    if k_found is None:
        # no convergence by plain iteration: try shooting with the best period guess
        scale = window_scale()
        ks = [k for k in range(1, kmax + 1) if prevs[-1] == prevs[-1 - k]]
        res = [np.linalg.norm(zs[-1] - zs[-1 - k]) for k in ks]
        k_found = ks[int(np.argmin(res))]
        if min(res) > 1e-2 * scale:
            return LimitCycle(False, reason=(
                f"orbit not found: the zero-velocity states did not settle to a cycle of "
                f"at most {kmax} events in {max_events} events from {start}"), stable=None,
                motion=Motion.IRREGULAR, notes=tuple(notes), **base)
    if accepted is None:
        prev0, z, scale = prevs[-1], zs[-1], window_scale()
        z, J, err = newton(z)
    if np.isfinite(err) and err <= 1e-8 * scale:
        # The orbit of k events may be a shorter one of d events (d divides k) traversed
        # k/d times: with a negative multiplier the iterates alternate about the orbit,
        # so the repeat after 2d events meets the detection's tolerance before the one
        # after d. Take the shortest d that closes at the converged point.
        for d in range(1, k_found):
            if k_found % d:
                continue
            gd = gmap(z, k=d, same_side=True)
            if gd is not None and np.linalg.norm(gd - z) <= 1e-8 * scale:
                k_found = d
                z, J, err = newton(z)
                break
    zr = z
    if not np.isfinite(err) or err > 1e-8 * scale:
        return LimitCycle(False, reason=(
            f"orbit not found: shooting did not converge (residual {err:.3g} relative "
            f"to state scale {scale:.3g})"), stable=None, motion=Motion.IRREGULAR,
            notes=tuple(notes), **base)
    mult = np.linalg.eigvals(J)
    mult = mult[np.argsort(-np.abs(mult))]
    stable = bool(np.abs(mult).max(initial=0.0) < 1.0)
    # one period: that of the last shooting evaluation when it started at the orbit found
    # (the converged Newton iterate), else propagated again from there
    segs = shot["segs"] if shot.get("z") is zr else events(zr, k_found)[1]
    if samples is None:  # the verdict and the period's figures, no orbit
        orbit, ptp, drift, amplitude = None, {}, {}, math.nan
        period = sum(s.duration for s in segs)
        stuck_t = sum(s.duration for s in segs if s.kind == "stick")
    else:
        orbit, ptp, drift, period, stuck_t = _sample_orbit(hyb, segs, samples)
        v = orbit.outputs["velocity"]
        amplitude = 0.5 * float(v.max() - v.min())
    rho = float(np.abs(mult).max(initial=0.0))
    if stable:
        reason = ("stable stick-slip cycle" if stuck_t > 0.0 else
                  "stable cycle without sticking (relay-like reversals)")
        reason += f" (largest multiplier {rho:.3g})"
    else:
        reason = (f"orbit unstable (it does not attract): the {k_found}-event cycle has a "
                  f"multiplier of modulus {rho:.3g} > 1, and the motion from {start} keeps "
                  f"sticking and slipping without settling to it")
    return LimitCycle(
        exists=bool(stable), motion=Motion.CYCLE if stable else Motion.IRREGULAR,
        period=period, frequency=2 * math.pi / period,
        amplitude=amplitude, peak_to_peak=ptp,
        stuck_fraction=stuck_t / period, stable=stable, reason=reason, orbit=orbit,
        multipliers=mult, events_per_period=k_found, drift=drift, notes=tuple(notes),
        **base)


def _why(end, v_sl, hyb, start, segs):
    """(motion, reason) for a run that left the stick-slip regime (a :class:`PhaseEnd`)."""
    if end is PhaseEnd.GRAZING:
        return Motion.UNDECIDED, (
            f"undecided: from {start} the flow reaches zero velocity where no slip can "
            f"leave it (a non-transversal switching: grazing, or a sliding mode of a loop "
            f"whose friction does not act directly on the velocity)")
    if end is PhaseEnd.SLIDING:
        loop, s = hyb.loop, segs[-1].sign
        try:
            x_eq, dx = loop.steady_ramp(loop.g - s * hyb.Tc * loop.b)
        except np.linalg.LinAlgError:
            return Motion.SLIDING, (
                f"no limit cycle: from {start} a slip phase did not return to zero "
                f"velocity within {hyb.tmax:.4g} s, and the loop has no steady sliding "
                f"state (the velocity ramps)")
        v_eq = loop.velocity(x_eq)
        v_scale = max(abs(loop.velocity(sg.x0)) for sg in segs) + abs(v_sl if v_sl == v_sl
                                                                        else 0.0)
        v_scale = max(v_scale, np.linalg.norm(loop.c) * np.linalg.norm(x_eq) + abs(loop.dv),
                      1e-300)
        if abs(v_eq) <= 1e-9 * v_scale and not np.any(dx):
            td = loop.applied(x_eq) if not hyb.switching else math.inf
            sticks = abs(td) <= hyb.Ts
            return (Motion.STUCK if sticks else Motion.SLIDING), (
                f"no limit cycle: from {start} the slip approaches zero velocity without "
                f"reaching it (its equilibrium has v = 0"
                + (f" and applied torque {td:.6g} N m <= Ts: the axis comes to rest there)"
                   if sticks else ")"))
        return Motion.SLIDING, (
            f"no limit cycle: steady sliding attracts from {start} (a slip phase did not "
            f"return to zero velocity within {hyb.tmax:.4g} s; steady sliding velocity "
            f"{v_sl:.6g} rad/s at the friction law's input)")
    return Motion.STUCK, (f"no limit cycle: the axis sticks for good from {start} (the "
                          f"applied torque stays below Ts for {hyb.tmax:.4g} s)")


def _sample_orbit(hyb, segs, samples):
    loop = hyb.loop
    total = sum(s.duration for s in segs)
    ts, Xs, Ts_, stk = [], [], [], []
    t0 = 0.0
    for sg in segs:
        npts = max(32, int(math.ceil(samples * sg.duration / total)) + 1)
        t, X = sample_segment(hyb.flow_of(sg), sg.x0, sg.duration, npts)
        ts.append(t0 + t)
        Xs.append(X)
        Ts_.append(hyb.friction_along(sg, X))
        stk.append(np.full(t.size, sg.kind == "stick"))
        t0 += sg.duration
    t, X, T, stuck = (np.concatenate(a) for a in (ts, Xs, Ts_, stk))
    U_in = np.tile(loop.u_e, (t.size, 1))
    U_in[:, loop.i_f] = T
    Y = X @ loop.C.T + U_in @ loop.D.T
    Y[stuck, loop.i_v] = 0.0  # held at zero (removes rounding of the constrained flow)
    # total shift along the invariant directions over the period (ramping outputs)
    x_end = sample_segment(hyb.flow_of(segs[-1]), segs[-1].x0, segs[-1].duration, 2)[1][-1]
    if loop.N0.size:
        shift = loop.N0 @ (loop.N0.T @ (x_end - segs[0].x0))
    else:
        shift = np.zeros(loop.n)
    outputs, ptp, drift = {}, {}, {}
    dy = loop.C @ shift
    for j, nm in enumerate(loop.output_names):
        y = Y[:, j]
        scale = max(np.abs(y).max(), 1e-300)
        if abs(dy[j]) > 1e-9 * scale:
            rate = dy[j] / total
            drift[nm] = float(rate)
            y = y - rate * t
        outputs[nm] = Y[:, j]
        ptp[nm] = _refined_ptp(t, y)
    states = X * loop.scale[None, :] if loop.scale is not None else X
    orbit = Orbit(t=t, states=states, outputs=outputs, friction=T, stuck=stuck)
    stuck_time = sum(s.duration for s in segs if s.kind == "stick")
    return orbit, ptp, drift, total, stuck_time


def _refined_ptp(t, y):
    """Peak-to-peak with a parabolic refinement of interior extrema."""

    def ext(i, sgn):
        if 0 < i < y.size - 1 and t[i + 1] > t[i] > t[i - 1]:
            y0, y1, y2 = y[i - 1], y[i], y[i + 1]
            den = y0 - 2 * y1 + y2
            if den != 0.0:
                return y1 - 0.125 * (y2 - y0) ** 2 / den
        return y[i]

    return float(ext(int(np.argmax(y)), 1) - ext(int(np.argmin(y)), -1))


# -------------------------------------------------------------------------- DF method
def _freqresp(A, b, c, w):
    """c (j w I - A)^{-1} b for every w: O(n^2) Hessenberg solves for a scan, a dense
    solve for a few frequencies (the refinement steps)."""
    return frequency_response(A, b, c, w)[:, 0, 0]


def _bias_df(A, B, Tc):
    # a Stribeck law's level (toolkit.friction.law_analysis.StribeckLevel)
    if hasattr(Tc, "bias_df"):
        return Tc.bias_df(A, B)
    return bias_describing_function(A, B, Tc)


def _coulomb_bias_df(A, B, Tc):
    NA, NB = _bias_df(A, B, Tc)
    return float(NA), float(NB)


def _predict_df(loop, Tc, Ts, omega):
    # DC balance of the mean velocity: B = v_e0 + h0 * mean(T), mean(T) = -N_B B
    v_sl, sl_stable = _sliding(loop, Tc)
    base = dict(method="df", sliding_velocity=v_sl, sliding_stable=sl_stable)
    if loop.autonomous:  # no exogenous input: the odd law's cycle has no bias
        v_e0, h0 = 0.0, 0.0
    else:
        try:
            x_e, _ = loop.steady_ramp(loop.g)
            x_1, _ = loop.steady_ramp(loop.b)
        except np.linalg.LinAlgError:
            return LimitCycle(False, reason=(
                "describing function undecided: the exogenous inputs drive an integrator "
                "that the velocity sees, so the loop has no DC balance for the bias"),
                **base)
        v_e0 = loop.velocity(x_e)
        h0 = float(loop.c @ x_1)

    def bias(Aa):
        return _dc_bias(Aa, Tc, v_e0, h0)

    try:
        bias(1.0)
    except _NoBalance as e:
        return LimitCycle(False, reason=f"describing function undecided: {e}", **base)

    # phase crossovers: Im H(jw) = 0 with Re H(jw) < 0
    lam = np.linalg.eigvals(loop.A)
    mag = np.abs(lam[np.abs(lam) > _ZERO_TOL * (np.abs(lam).max(initial=0.0) or 1.0)])
    wlo = 1e-3 * (mag.min() if mag.size else 1.0)
    whi = 1e3 * (mag.max() if mag.size else 1.0)
    w = np.geomspace(wlo, whi, 4000) if omega is None else omega

    def Hjw(ww):
        return _freqresp(loop.A, loop.b, loop.c, ww)

    im = Hjw(w).imag
    cands = []
    for i in np.flatnonzero(np.sign(im[:-1]) * np.sign(im[1:]) < 0):
        wc = brentq(lambda ww: Hjw(ww)[0].imag, w[i], w[i + 1], xtol=1e-14 * w[i])
        Hc = Hjw(wc)[0]
        if Hc.real < 0:
            cands.append((wc, -1.0 / Hc.real))  # required N_A
    const_bias = abs(h0) < 1e-14 or v_e0 == 0.0
    B0 = bias(1.0)

    def NA_of(amps):
        amps = np.asarray(amps, dtype=float)
        if const_bias:
            return np.asarray(_bias_df(amps, np.full(amps.shape, B0), Tc)[0], dtype=float)
        return np.array([_coulomb_bias_df(a, bias(a), Tc)[0] for a in amps.ravel()])

    inter = []
    for wc, Nreq in cands:
        a_lo = abs(B0)
        grid = (a_lo * np.geomspace(1.0 + 1e-9, 1e9, 600) if a_lo > 0 else
                np.geomspace(1e-9, 1e9, 600) * (4 * Tc / (math.pi * Nreq)))
        vals = NA_of(grid) - Nreq
        for i in np.flatnonzero(np.sign(vals[:-1]) * np.sign(vals[1:]) < 0):
            a = brentq(lambda aa, Nreq=Nreq: _coulomb_bias_df(aa, bias(aa), Tc)[0] - Nreq,
                       grid[i], grid[i + 1], xtol=1e-15 * grid[i], rtol=1e-14)
            B = bias(a)
            st = _loeb(loop, a, wc, Tc, bias)
            inter.append(dict(amplitude=a, frequency=wc, bias=B, stable=st))
    # python-control's describing-function response draws the curves in .plot() (built
    # there, as its polyline intersection search costs more than the analysis above)
    amps = (np.geomspace(abs(B0) * 1.0001, abs(B0) * 1e4, 60) if B0 != 0 else
            np.geomspace(1e-6, 1e6, 60) * 4 * Tc / math.pi)
    w_plot = np.geomspace(wlo, whi, 400) if omega is None else w
    resp = dict(A=loop.A, b=loop.b, c=loop.c, Tc=Tc, v_e0=v_e0, h0=h0, biased=B0 != 0,
                amps=amps, omega=w_plot)  # plain data: the result pickles
    stable_ones = [d for d in inter if d["stable"]]
    note = ("stiction is not representable in a describing function: Coulomb level Tc "
            f"used (Ts/Tc = {Ts / Tc:.4g} ignored)")
    if not stable_ones:
        why = ("no intersection of the Nyquist curve with -1/N" if not inter
               else "no stable intersection (Loeb criterion)")
        return LimitCycle(False, reason=f"no limit cycle: {why}; {note}", stable=False if inter
                          else None, intersections=inter, _df=resp, notes=(note,), **base)
    best = max(stable_ones, key=lambda d: d["amplitude"])
    a, wc = best["amplitude"], best["frequency"]
    NA = _coulomb_bias_df(a, best["bias"], Tc)[0]
    # fundamental of each output: y1 = G_y(jw) * T1, T1 = -N_A * v1, |v1| = a
    ptp = {}
    Gw = frequency_response(loop.A, loop.B, loop.C, [wc])[0] + loop.D
    for j, nm in enumerate(loop.output_names):
        ptp[nm] = float(2 * a * NA * abs(Gw[j, loop.i_f])) if nm != "velocity" else 2 * a
    return LimitCycle(True, period=2 * math.pi / wc, frequency=wc, amplitude=a,
                      peak_to_peak=ptp, stable=True, reason=note, intersections=inter,
                      _df=resp, notes=(note,) if Ts != Tc else (), **base)


def _loeb(loop, a, wc, Tc, bias):
    """Loeb criterion via the equivalent-gain loop: the pair near j wc must move into the
    left half-plane as the amplitude grows (and out of it as it shrinks)."""
    re = []
    for f in (1 + 1e-4, 1 - 1e-4):
        aa = a * f
        N = _coulomb_bias_df(aa, bias(aa), Tc)[0]
        lam = np.linalg.eigvals(loop.A - N * np.outer(loop.b, loop.c))
        re.append(lam[np.argmin(np.abs(lam - 1j * wc))].real)
    return bool(re[0] < 0 < re[1])


class _NoBalance(ValueError):
    pass


def _dc_bias(A, Tc, v_e0, h0):
    """Mean velocity B with B = v_e0 + h0 * mean(T), mean(T) = -N_B(A, B) B.

    ``v_e0`` is the steady velocity the exogenous inputs give without friction, ``h0``
    the DC gain from a constant friction torque to the velocity (0 with integral
    action: then B = v_e0 exactly).
    """
    if v_e0 == 0.0 or abs(h0) < 1e-14:
        return v_e0

    def f(B):
        _, NB = _coulomb_bias_df(A, B, Tc)
        return B + h0 * NB * B - v_e0

    lo, hi = sorted((0.0, v_e0))
    flo, fhi = f(lo if lo != 0.0 else 1e-300 * np.sign(v_e0)), f(hi)
    if fhi == 0.0:
        return hi
    if np.sign(flo) == np.sign(fhi):
        raise _NoBalance(f"the DC balance of the mean velocity has no solution between 0 "
                         f"and {v_e0:.6g} (DC gain from friction to velocity {h0:.6g})")
    return brentq(f, lo, hi, xtol=1e-15 * abs(v_e0))


def _biased_coulomb(Tc, v_e0, h0):
    """Coulomb element seen by the sinusoidal part of B(A) + A sin(theta) (for plotting).

    The class is made on first use: its base, ``toolkit.friction.CoulombFriction``,
    imports python-control, which the predictions themselves do not need.
    """
    from toolkit.friction import CoulombFriction

    class _BiasedCoulomb(CoulombFriction):
        def __init__(self, Tc, v_e0, h0):
            super().__init__(Tc)
            self.v_e0, self.h0 = v_e0, h0

        def _describing_function(self, A):
            def one(a):
                if not a > 0:  # NaN stays NaN; A = 0 is the relay's infinite gain
                    return math.inf if a == 0 else math.nan
                return _coulomb_bias_df(a, _dc_bias(a, self.Tc, self.v_e0, self.h0),
                                        self.Tc)[0]

            return np.vectorize(one, otypes=[float])(A)

    return _BiasedCoulomb(Tc, v_e0, h0)


# --------------------------------------------------------------------------- public API
def _flip_friction_input(plant):
    """The plant with its ``friction`` input negated (same signals, same names)."""
    if isinstance(plant, PlantMatrices):
        from dataclasses import replace

        flip = np.where(np.arange(len(plant.inputs)) == plant.friction, -1.0, 1.0)
        return replace(plant, B=plant.B * flip, D=plant.D * flip)
    import control as ct

    i = list(plant.input_labels).index("friction") if "friction" in plant.input_labels \
        else None
    if i is None:
        return plant  # check_plant names what is missing
    B, D = np.array(plant.B, dtype=float), np.array(plant.D, dtype=float)
    B[:, i] *= -1.0
    D[:, i] *= -1.0
    return ct.ss(plant.A, B, plant.C, D, plant.dt, inputs=list(plant.input_labels),
                 outputs=list(plant.output_labels), states=list(plant.state_labels))


@single_blas
def predict_limit_cycle(plant, friction=None, inputs=None, method="exact", *, x0=None,
                        max_events=400, grid_step=None, max_phase_time=None,
                        samples=ORBIT_SAMPLES,
                        omega=None, band=0.0, feedback=-1):
    """Predict the friction limit cycle of a linear loop with constant exogenous inputs.

    Parameters
    ----------
    plant : control.StateSpace or TelescopeModel
        Continuous linear loop (controller included, friction removed) with an input
        ``friction`` (torque T, N m) and an output ``velocity`` (rad/s) that the law
        reads, no feedthrough between them, of any relative degree (see Notes for what
        each method covers). Other inputs are exogenous. A model with ``.plant``
        and ``.friction`` (``toolkit.models.telescope.gbt()``) may be given instead, with
        ``friction`` omitted.
    friction : Karnopp or CoulombFriction
        The law: Coulomb level ``Tc`` (N m) and stiction ``Ts`` (N m, ``Ts = Tc`` when
        absent, which makes it a relay). The band ``vc`` of a Karnopp law is not used:
        the exact method is the continuous limit ``vc -> 0``.
    inputs : dict of str to float, optional
        Constant exogenous inputs, e.g. ``{"rate": 5.2e-6}`` (rad/s) for a telescope
        tracking, ``{"setpoint": 1.0}`` for a positioning loop; missing ones are zero.
        A ``rate`` must be > 0.
    method : {"exact", "df"}
        Exact stick-slip orbit, or describing-function harmonic balance.
    x0 : array_like, optional
        Start of the search for the exact orbit, in the plant's state coordinates. The
        default is rest, x = 0, as the reference simulator, except for an autonomous
        loop (every exogenous input zero), for which rest is an equilibrium: there the
        default is the describing function's cycle at its upward zero crossing, so that
        an existing cycle is found. The orbit found is the one that attracts from the
        start; ``notes`` says which start was used.
    max_events : int
        Zero-velocity events iterated before shooting (exact).
    grid_step : float, optional
        Grid step (s) on which event functions are bracketed; default pi / (8 w_max)
        with w_max the fastest oscillation of the slip and stick dynamics, and at most
        ``0.1 / |lambda|_min``.
    max_phase_time : float, optional
        Longest phase (s) before the verdict "sticks for good" / "sliding attracts";
        default 60 / (slowest decay rate of the dynamics).
    samples : int or None
        Samples of the analytic solution over one period (exact). The default 40000
        resolves the ringing of the pinion torque in each slip of the GBT model (4000
        left its peak-to-peak 3 % low); the cost is dominated by the shooting, not by
        the sampling. None: the verdict, period, multipliers and stuck fraction only,
        without sampling the orbit (``orbit`` None, ``amplitude`` NaN,
        ``peak_to_peak`` and ``drift`` empty), for callers that need the verdict.
    omega : array_like, optional
        Frequency grid (rad/s) for the Nyquist curve (df).
    band : float or "law"
        Velocity band (rad/s) at which a slip ends (exact). 0 (default) is the
        continuous law; ``"law"`` takes the Karnopp band ``vc``, as the discrete law of
        the paper (eq. 1a) and the reference simulator do: a slip that enters
        ``|v| <= vc`` sticks and the velocity is set to zero (the state is projected
        onto ``v = 0`` along the friction input, the impulse of that step).
    feedback : {-1, 1}
        How the plant's ``friction`` input is connected. -1 (default): the input
        receives the friction torque ``T = -F(v)``, ``F(v) = Tc sgn v`` the odd law,
        which is the toolkit's convention and python-control's negative feedback
        ``u = -F(y)`` of ``describing_function_response``. 1: the input receives
        ``+F(v)`` (a plant that subtracts the friction itself, or a positive-feedback
        loop); the analysis then flips the sign of that input, and every number is that
        of the plant as given.

    Returns
    -------
    LimitCycle

    Notes
    -----
    Exact method. In slip with sign s the flow is ``x' = A x + B_e u_e - Tc s B_f``; a
    slip ends at the first ``t > 0`` with ``v = 0``. There the applied torque
    ``Td = C_v (A x + B_e u_e) / (C_v B_f)`` (the continuous analogue of the paper's
    eq. 6, the torque the friction must cancel to hold ``v' = 0``) decides: stick if
    ``|Td| <= Ts``, otherwise immediate reversal. In stick, ``x' = P (A x + B_e u_e)``
    with ``P = I - B_f C_v / (C_v B_f)``, which keeps ``v = 0``; breakaway when
    ``|Td| = Ts``, then slip in the direction of ``Td``. Each phase is an affine flow
    solved by the exponential of ``[[A, w], [0, 0]]``; event times are bracketed on a
    grid of the exact solution and located with Brent's method to about 1e-13 relative.
    The return map from one zero-velocity event to the next, ``k`` times (``k`` <= 12
    found by iterating from ``x0`` until the events repeat; a loose repeat shoots
    early, and its cycle is kept only if it is stable and the iteration approaches it),
    is solved for its fixed point by Newton's method in orthonormal coordinates on the
    section ``v = 0`` modulo
    the invariant directions (``A d = 0``, ``C_v d = 0``: absolute angles of a tracking
    axis, which ramp; their multiplier 1 is excluded by the coordinates). The
    Jacobian is exact: transition matrices ``e^{A_i tau_i}`` of the phases and
    saltation matrices at the events. Its eigenvalues are the multipliers; a stick
    phase makes one of them exactly zero (a shift of the stick-onset state along the
    stick flow only changes when the stick began), which does not affect stability.

    Near a critical rate the motion may settle to no cycle of at most 12 events (an
    unstable or quasi-periodic cycle, chaos); the result is then ``motion ==
    "irregular"``, ``exists`` False, with the reason.

    What the exact method covers. The flow above needs ``C_v B_f > 0`` (relative degree
    one, the friction decelerating the velocity it reads): only then can the friction
    hold ``v = 0``. For a Coulomb-only law (``Ts = Tc``, a relay) the exact method also
    covers every other loop, of any relative degree and either sign of ``C_v B_f``:
    nothing sticks, every zero crossing of ``v`` reverses the relay (the switching
    orbit of Tsypkin and Hamel), the reset at a crossing is the identity, and the
    saltation matrices give the exact Jacobian as before. A loop with stiction
    (``Ts > Tc``) and ``C_v B_f <= 0`` is outside the method: the result says so
    (``motion == "undecided"``) and ``method="df"`` applies. All decisions are
    independent of the realisation: the state is balanced by a diagonal scaling,
    zero eigenvalues are judged against the spectral radius, and ``C_v B_f`` against
    its own rounding noise.

    Describing function. The fundamental of ``Tc sgn(B + a sin theta)`` (bias ``B``:
    the mean velocity, fixed by the DC balance of the loop with the mean friction),
    ``1 + N_A(a, B) H(j w) = 0`` with ``H`` the transfer function from friction to
    velocity. Stiction cannot be represented by a describing function of a static law;
    ``Tc`` is used and the result says so. Stability by the Loeb criterion, applied to
    the equivalent-gain loop ``A - N_A B_f C_v``: its pair near ``j w`` must move into
    the left half-plane as the amplitude grows. Each output's peak-to-peak is that of
    its fundamental, ``2 a N_A |G_y(j w)|`` (``G_y`` from friction to the output).

    References
    ----------
    Gawronski and Parvin (1997), eq. 1a-1b, 4, 5-7; Gelb and Vander Velde (1968);
    Olsson and Astrom (2001). See the module docstring.

    Examples
    --------
    A PID-positioned mass with stiction 60 % above its Coulomb friction hunts about the
    set-point (the plant of :func:`toolkit.models.examples.pid_mass`):

    >>> from toolkit.models.examples import pid_mass
    >>> from toolkit.friction.karnopp import Karnopp
    >>> from toolkit.analysis.limitcycle import predict_limit_cycle
    >>> lc = predict_limit_cycle(pid_mass(), Karnopp(0.5, 0.8, 1e-7), {"setpoint": 1.0})
    >>> lc.exists, lc.stable, lc.events_per_period
    (True, True, 2)
    >>> f"period {lc.period:.3f} s, position p-p {lc.peak_to_peak['position'] * 1e3:.2f} mm"
    'period 28.735 s, position p-p 94.83 mm'
    """
    method = check.choice("method", method, ("exact", "df"))
    if isinstance(feedback, bool) or feedback not in (-1, 1):
        raise check.ParameterError(
            "feedback", f"feedback must be -1 (the input receives T = -F(v)) or 1 (it "
                        f"receives +F(v)), got {feedback!r}")
    name = _loop_name(plant)
    plant, friction = _model_parts(plant, friction)
    if feedback == 1:
        plant = _flip_friction_input(plant)
    Tc, Ts = _friction_levels(friction)
    loop = _loop_from_plant(plant, inputs)
    _check_friction_resolved(loop, Tc)
    if omega is not None:
        omega = np.sort(check.finite_array("omega", omega, positive_=True).ravel())
        if omega.size < 10:
            raise check.ParameterError(
                "omega", f"omega must hold at least 10 frequencies, got {omega.size}")
    if method == "df":
        from toolkit.friction.laws import LuGre, Stribeck

        if isinstance(friction, Stribeck | LuGre):  # the Stribeck curve's DF
            from toolkit.friction.law_analysis import StribeckLevel

            Tc = StribeckLevel(friction)
        return _named(_predict_df(loop, Tc, Ts, omega), name)
    if x0 is not None:
        x0 = check.finite_array("x0", x0).ravel()
        if x0.size != loop.n:
            raise check.ParameterError(
                "x0", f"x0 must have {loop.n} entries (the plant's states), got "
                      f"{x0.size}")
        x0 = x0 / loop.scale  # into the balanced coordinates
    max_events = check.integer("max_events", max_events, 10)
    if grid_step is not None:
        grid_step = check.positive("grid_step", grid_step)
    if max_phase_time is not None:
        max_phase_time = check.positive("max_phase_time", max_phase_time)
    if samples is not None:
        samples = check.integer("samples", samples, 100)
    if isinstance(band, str):
        check.choice("band", band, ("law",))
        band = getattr(friction, "vc", None)
        if band is None:
            raise check.ParameterError(
                "band", "band='law' needs a friction law with a band vc (Karnopp)")
    band = check.nonnegative("band", band)
    return _named(_predict_exact(loop, Tc, Ts, x0, max_events, grid_step, max_phase_time,
                                 samples, band), name)


def _loop_name(plant) -> str:
    """The name titles give the loop: a model's, else the plant's own (not the generated
    ``sys[7]`` of python-control)."""
    return _summary.display_name(getattr(plant, "name", "")) or _summary.display_name(
        getattr(getattr(plant, "plant", None), "name", ""))


def _named(result: LimitCycle, name: str) -> LimitCycle:
    result.name = name
    return result


@single_blas
def critical_rate(plant, friction=None, rate_input="rate", bracket=(1e-7, 1e-4), *,
                  inputs=None, method="exact", rtol=1e-3, **options):
    """The tracking rate below which a friction limit cycle appears.

    Bisection on the persistence of stick-slip from rest (exact: the hybrid flow from
    rest keeps returning to zero velocity, as a stable cycle or irregularly) or on a
    stable harmonic-balance solution (df), between a rate with stick-slip and one
    without.

    Parameters
    ----------
    plant : control.StateSpace or TelescopeModel
        As for :func:`predict_limit_cycle`.
    friction : Karnopp or CoulombFriction, optional
        The law (omitted with a model).
    rate_input : str
        Name of the plant input that carries the tracking rate.
    bracket : (float, float)
        Rates (rad/s), ``0 < lo < hi``: a cycle is expected at ``lo`` and none at ``hi``.
    inputs : dict, optional
        Other constant inputs.
    method : {"exact", "df"}
    rtol : float
        Relative width of the final bracket.
    **options
        Passed to :func:`predict_limit_cycle`.

    Returns
    -------
    CriticalRate

    Notes
    -----
    With the exact method the boundary is where the stick-slip motion reached from rest
    stops: its slip phase no longer returns to zero velocity (a grazing bifurcation).
    Near it the orbit may change period or lose stability without the motion becoming
    smooth (seen on the GBT-like model), so persistence, not the stability of one orbit,
    is bisected; pass ``band="law"`` to end slips at the law's band as the simulator
    does. Steady sliding is locally stable at every rate when the linear loop is
    stable and the sliding velocity is not zero, so below the boundary sliding and
    stick-slip coexist and the start decides; the result reports ``sliding_stable``.
    The boundary is assumed unique in the bracket.
    """
    plant, friction = _model_parts(plant, friction)
    if not isinstance(rate_input, str):
        raise check.ParameterTypeError(
            "rate_input", f"rate_input must be an input name, got {rate_input!r}")
    try:
        lo, hi = bracket
    except (TypeError, ValueError):
        raise check.ParameterError(
            "bracket", f"bracket must be a pair (lo, hi) of rates, got {bracket!r}") from None
    lo = check.positive("bracket[0]", lo)
    hi = check.positive("bracket[1]", hi)
    if not lo < hi:
        raise check.ParameterError("bracket", f"bracket must satisfy lo < hi, got {bracket!r}")
    rtol = check.in_range("rtol", rtol, 0.0, 0.5, lo_open=True)
    base = dict(inputs or {})
    if rate_input in base:
        raise check.ParameterError(
            "inputs", f"inputs must not contain the rate input {rate_input!r}")
    names = list(plant.inputs if isinstance(plant, PlantMatrices)
                 else getattr(plant, "input_labels", None) or [])
    if not hasattr(plant, "A") or rate_input not in names:
        raise check.ParameterError(
            "rate_input", f"rate_input must name an input of the plant, got {rate_input!r}; "
                          f"inputs: {names}")
    evals = []
    if method == "exact":  # the verdict needs no sampled orbit
        options.setdefault("samples", None)

    def has_cycle(r):
        lc = predict_limit_cycle(plant, friction, {**base, rate_input: r}, method, **options)
        ok = (lc.motion in ("cycle", "irregular")) if method == "exact" else bool(lc.exists)
        evals.append((r, ok))
        return ok, lc

    ok_lo, lc_lo = has_cycle(lo)
    ok_hi, _ = has_cycle(hi)
    if not ok_lo or ok_hi:
        return CriticalRate(math.nan, lo, hi, method, evals, lc_lo.sliding_stable, reason=(
            f"undecided: bracket must have a cycle at lo and none at hi, got cycle at "
            f"lo={ok_lo}, at hi={ok_hi}"))
    while hi - lo > rtol * lo:
        mid = math.sqrt(lo * hi)
        ok, lc = has_cycle(mid)
        if ok:
            lo, lc_lo = mid, lc
        else:
            hi = mid
    return CriticalRate(math.sqrt(lo * hi), lo, hi, method, evals, lc_lo.sliding_stable,
                        reason=("rate above which stick-slip from rest stops (its slip "
                                "phase no longer returns to zero velocity)"
                                if method == "exact" else
                                "rate above which harmonic balance has no stable solution"))


# ------------------------------------------------------------- against the simulator
@dataclass(repr=False)
class SimulatedCycle(_summary.Summary):
    """The settled limit cycle of the reference simulator, beside a prediction.

    Measured over the last whole orbit of one long run from ``x0``: the interval between
    the last stick onset and the one ``events_per_period`` stick onsets before it (for a
    relay, Ts = Tc, which never sticks: between downward zero crossings of the velocity,
    one per period).

    Attributes
    ----------
    period : float
        Simulated period, s.
    peak_to_peak : dict of str to float
        Every named output (or those asked for) to its peak-to-peak over the last orbit,
        in its own unit; outputs that the prediction reports as drifting are detrended by
        its ``drift`` rate first, as :class:`LimitCycle` does.
    stuck_fraction : float
        Fraction of the last orbit's steps with the velocity held at zero.
    events_per_period : int
        Zero-velocity events per period, from the prediction.
    t_start, t_end : float
        The last orbit in the run, s.
    duration, dt : float
        The run: simulated time and step, s.
    settling : float
        Largest relative change, period and every peak-to-peak, between the last orbit
        and the one before it: how settled the run is (dt effects included).
    period_error : float
        ``prediction.period / period - 1``.
    peak_to_peak_error : dict of str to float
        ``prediction.peak_to_peak[name] / peak_to_peak[name] - 1``.
    stuck_fraction_error : float
        ``prediction.stuck_fraction - stuck_fraction`` (absolute).
    t : numpy.ndarray
        Time of the last orbit from its start, s.
    outputs : dict of str to numpy.ndarray
        The measured outputs along the last orbit (not detrended).
    prediction : LimitCycle
        The prediction measured against.
    """

    period: float
    peak_to_peak: dict
    stuck_fraction: float
    events_per_period: int
    t_start: float
    t_end: float
    duration: float
    dt: float
    settling: float
    period_error: float
    peak_to_peak_error: dict
    stuck_fraction_error: float
    t: np.ndarray = field(repr=False, default_factory=lambda: np.zeros(0))
    outputs: dict = field(repr=False, default_factory=dict)
    prediction: LimitCycle | None = field(repr=False, default=None)

    def _summary(self):
        rows = [("period", self.period, "s"), ("period error", self.period_error, "%"),
                ("stuck fraction", self.stuck_fraction, "%"),
                ("stuck fraction error", self.stuck_fraction_error, "%"),
                ("events per period", self.events_per_period, ""),
                ("run", self.duration, "s"), ("step", self.dt, "ms"),
                ("settling", self.settling, "%")]
        rows += [(f"p-p {nm}", v, _summary.signal_unit(nm))
                 for nm, v in list(self.peak_to_peak.items())[:2]]
        rows += [(f"p-p {nm} error", v, "%")
                 for nm, v in list(self.peak_to_peak_error.items())[:2]]
        return (f"SimulatedCycle: last orbit {self.t_start:.4g}-{self.t_end:.4g} s of a "
                f"{self.duration:.4g} s run"), rows

    def relative_errors(self, prediction):
        """Errors of another prediction (e.g. ``method="df"``) against this cycle.

        Returns a dict with ``period`` (relative), ``peak_to_peak`` (dict of relative
        errors, for the outputs both report) and ``stuck_fraction`` (absolute, NaN when
        the prediction has none); NaN throughout when ``prediction.exists`` is False.
        """
        if not getattr(prediction, "exists", False):
            return {"period": math.nan, "peak_to_peak": {}, "stuck_fraction": math.nan}
        return {"period": prediction.period / self.period - 1.0,
                "peak_to_peak": {n: prediction.peak_to_peak[n] / p - 1.0
                                 for n, p in self.peak_to_peak.items()
                                 if n in prediction.peak_to_peak and p > 0},
                "stuck_fraction": prediction.stuck_fraction - self.stuck_fraction}

    def plot(self, outputs=("velocity",), ax=None):
        """The simulated last orbit of the named outputs, and the predicted orbit over it;
        returns a ``matplotlib.figure.Figure``.

        The exact orbit is started at whichever of its stick onsets (zero crossings for a
        relay) makes it closest to the simulated one in velocity. Units as in
        :meth:`LimitCycle.plot`; ``ax``: axes to draw on (one per output).
        """
        from toolkit.plotting import figures

        names = [outputs] if isinstance(outputs, str) else list(outputs)
        for nm in names:
            if nm not in self.outputs:
                raise check.ParameterError(
                    "outputs", f"outputs must name measured outputs, got {nm!r}; "
                               f"allowed: {', '.join(self.outputs)}")
        fig, axes = figures.result_axes(ax, len(names), height=1.8)
        shifted = self.aligned_prediction()
        for a, nm in zip(axes, names, strict=False):
            size, unit = figures.signal_scale(nm)
            a.plot(self.t, self.outputs[nm] / size, label="simulated, last orbit")
            if shifted is not None and nm in shifted[1]:
                a.plot(shifted[0], shifted[1][nm] / size, "--", label="exact orbit")
            a.set_ylabel(f"{nm.replace('_', ' ')}\n[{unit}]")
        axes[0].legend(fontsize=8)
        axes[-1].set_xlabel("time in orbit [s]")
        name = getattr(self.prediction, "name", "")
        return figures.titled(fig, f"Simulated limit cycle{f' of {name}' if name else ''}: "
                                   f"period {self.period:.4g} s (predicted error "
                                   f"{100 * self.period_error:+.2g} %), step "
                                   f"{self.dt * 1e3:.3g} ms", ax)

    def aligned_prediction(self):
        """The predicted orbit in the simulated orbit's time, ``(t, outputs)``.

        The exact orbit is started at whichever of its stick onsets (downward zero
        crossings for a relay) brings its velocity closest, in the mean square, to the
        simulated last orbit; ``t`` runs over one period from there (s) and ``outputs``
        maps every output name to its values. None when the prediction has no orbit.
        """
        orb = getattr(self.prediction, "orbit", None)
        if orb is None or "velocity" not in self.outputs:
            return None
        t, T = orb.t, self.prediction.period
        st = np.asarray(orb.stuck, dtype=bool)
        v = orb.outputs["velocity"]
        starts = np.flatnonzero(~st[:-1] & st[1:]) + 1
        if starts.size == 0:
            starts = np.flatnonzero((v[:-1] > 0) & (v[1:] <= 0)) + 1
        best = None
        for i in starts:
            tt = np.mod(t - t[i], T)
            order = np.argsort(tt, kind="stable")
            vv = np.interp(self.t, tt[order], v[order])
            d = float(np.mean((vv - self.outputs["velocity"]) ** 2))
            if best is None or d < best[0]:
                best = (d, tt[order], order)
        if best is None:
            return None
        _, tt, order = best
        return tt, {n: y[order] for n, y in orb.outputs.items()}


def compare_with_simulation(prediction, plant, friction=None, inputs=None, *, x0=None,
                            duration=None, dt=1e-3, outputs=None) -> SimulatedCycle:
    """Measure the settled limit cycle in the reference simulator, for a prediction.

    One run of :func:`toolkit.simulation.simulator.simulate` from ``x0``, long enough to hold
    several
    orbits; the period, peak-to-peak of every output and stuck fraction are measured over
    its last whole orbit (``prediction.events_per_period`` stick onsets), which is the
    statistic :func:`predict_limit_cycle` returns. A window shorter than one orbit (the
    paper's 35-40 s of a run from rest) is a different statistic.

    Parameters
    ----------
    prediction : LimitCycle
        An existing exact cycle (``method="exact"``): it gives the events per period
        and the period that sets the default duration.
    plant : control.StateSpace or TelescopeModel
        The loop the prediction was made for (toolkit convention: inputs ``friction``,
        outputs ``velocity``), or a model with ``.plant`` and ``.friction``.
    friction : Karnopp, optional
        The law (the simulator reads its band ``vc``); default the model's.
    inputs : dict of str to float, optional
        The same constant exogenous inputs as the prediction, e.g. ``{"rate": 5.2e-6}``
        (rad/s).
    x0 : array_like, optional
        Initial state (default at rest, x = 0, as the prediction).
    duration : float, optional
        Simulated time, s; default ``max(200 s, 5 periods)``. It must hold at least two
        whole orbits after the first quarter of the run.
    dt : float
        Simulator step, s (1 ms: events quantised to 1 ms, relative errors ~1e-4 on the
        GBT-like cycle of 51.9 s).
    outputs : sequence of str, optional
        Outputs to measure; default every named output.

    Returns
    -------
    SimulatedCycle

    Raises
    ------
    ValueError
        If the prediction has no cycle, or the run holds fewer than two whole orbits
        (it stopped sticking, or ``duration`` is too short).

    Notes
    -----
    The simulator's events fall on its steps, so the period and peak-to-peak carry
    errors of order ``dt / period``; ``settling`` (the change from the previous orbit)
    shows whether the start-up transient has died out.

    References
    ----------
    .. [1] W. Gawronski and B. Parvin, "Radiotelescope low rate tracking using dither",
       JPL / AIAA 1997, section II and Fig. 4 (the stick-slip cycle at 0.3 mdeg/s,
       simulated with eq. 1, 4-7).
    """
    from toolkit.simulation.simulator import simulate

    plant, friction = _model_parts(plant, friction)
    if not isinstance(prediction, LimitCycle):
        raise check.ParameterTypeError(
            "prediction", f"prediction must be a LimitCycle from predict_limit_cycle, got "
                          f"{type(prediction).__name__}")
    if not prediction.exists or prediction.events_per_period < 1:
        raise check.ParameterError(
            "prediction", f"prediction has no exact cycle to compare "
                          f"({prediction.reason or prediction.method})")
    T = float(prediction.period)
    dt = check.positive("dt", dt)
    duration = (max(200.0, 5.0 * T) if duration is None
                else check.positive("duration", duration))
    if dt > T / 20:
        raise check.ParameterError(
            "dt", f"dt must resolve the cycle (<= period / 20 = {T / 20:.4g} s), "
                  f"got {dt!r}")
    res = simulate(plant, friction, duration, dt, inputs=inputs, x0=x0)
    names = list(res.outputs) if outputs is None else (
        [outputs] if isinstance(outputs, str) else list(outputs))
    for nm in names:
        if nm not in res.outputs:
            raise check.ParameterError(
                "outputs", f"outputs must name outputs of the plant, got {nm!r}; "
                           f"allowed: {', '.join(res.outputs)}")
    relay = not prediction.stuck_fraction > 0
    v = res.velocity
    if relay:  # no stick: ends of slips are downward zero crossings, one per period
        idx = np.flatnonzero((v[:-1] > 0) & (v[1:] <= 0)) + 1
        k = max(1, prediction.events_per_period // 2)
    else:
        idx = np.flatnonzero(np.diff(res.stuck.astype(int)) == 1) + 1
        k = prediction.events_per_period
    idx = idx[res.t[idx] >= duration / 4]  # never the start-up transient
    if idx.size < 2 * k + 1:
        raise check.ParameterError(
            "duration", f"the run of {duration:g} s holds {idx.size} "
                        f"{'zero crossings' if relay else 'stick onsets'} after its first "
                        f"quarter, fewer than two whole orbits ({2 * k + 1}): the cycle "
                        "did not persist, or duration is too short")

    def orbit(i0, i1):
        tt = res.t[i0:i1]
        pp = {}
        for nm in names:
            y = res[nm][i0:i1]
            if nm in prediction.drift:
                y = y - prediction.drift[nm] * tt
            pp[nm] = float(np.ptp(y))
        return float(res.t[i1] - res.t[i0]), pp

    i0, i1 = int(idx[-1 - k]), int(idx[-1])
    period, ptp = orbit(i0, i1)
    prev_period, prev_ptp = orbit(int(idx[-1 - 2 * k]), i0)
    changes = [abs(prev_period / period - 1.0)]
    changes += [abs(prev_ptp[n] / p - 1.0) for n, p in ptp.items() if p > 0]
    stuck = float(np.mean(res.stuck[i0:i1]))
    out = SimulatedCycle(
        period=period, peak_to_peak=ptp, stuck_fraction=stuck,
        events_per_period=prediction.events_per_period, t_start=float(res.t[i0]),
        t_end=float(res.t[i1]), duration=float(duration), dt=float(dt),
        settling=float(max(changes)), period_error=math.nan, peak_to_peak_error={},
        stuck_fraction_error=math.nan, t=res.t[i0:i1 + 1] - res.t[i0],
        outputs={n: np.array(res[n][i0:i1 + 1]) for n in names}, prediction=prediction)
    err = out.relative_errors(prediction)
    out.period_error = err["period"]
    out.peak_to_peak_error = err["peak_to_peak"]
    out.stuck_fraction_error = err["stuck_fraction"]
    return out
