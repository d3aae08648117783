"""Compare a predicted limit cycle with the reference simulator's settled cycle.

:func:`compare_with_simulation` runs :func:`toolkit.simulation.simulator.simulate` long
enough for the start-up transient to die out and measures the last whole orbit, the
statistic :func:`~toolkit.analysis.limitcycle.predict_limit_cycle` returns; the result,
:class:`SimulatedCycle`, holds the measured cycle, its errors against the prediction and
the prediction itself.

References
----------
.. [1] W. Gawronski and B. Parvin, "Radiotelescope low rate tracking using dither",
   JPL / AIAA 1997, section II and Fig. 4 (the stick-slip cycle at 0.3 mdeg/s,
   simulated with eq. 1, 4-7).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from toolkit.analysis.loops import model_parts, with_rate
from toolkit.analysis.results import LimitCycle
from toolkit.core import checks as check
from toolkit.core import summary as _summary
from toolkit.core.signature import keywords

__all__ = ["SimulatedCycle", "compare_with_simulation"]


@keywords
@dataclass(repr=False)
class SimulatedCycle(_summary.Summary):
    """The settled limit cycle of the reference simulator, beside a prediction.

    Measured over the last whole orbit of one long run from ``x0``: the interval between
    the last stick onset and the one ``events_per_period`` stick onsets before it (for a
    relay, Ts = Tc, which never sticks: between downward zero crossings of the velocity,
    one per period).

    Parameters
    ----------
    period, peak_to_peak, stuck_fraction, events_per_period, t_start, t_end, duration, dt
        The attributes of the same names.
    settling, period_error, peak_to_peak_error, stuck_fraction_error, t, outputs, prediction
        The attributes of the same names.
    simulator
        The attribute of the same name.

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
    simulator : {"continuous", "sampled"}
        The loop simulated: ``"sampled"`` for an axis whose controller is sampled (the
        sampled servo's run, :meth:`toolkit.models.telescope.TelescopeModel.track`),
        else the continuous loop's.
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
    simulator: str = "continuous"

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

        Parameters
        ----------
        prediction : LimitCycle
            The other prediction.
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

        Parameters
        ----------
        outputs : str or sequence of str
            The measured outputs drawn (default the velocity).
        ax : matplotlib.axes.Axes or sequence of them, optional
            Axes to draw on, one per output (default a new figure).
        """
        from toolkit.plotting import figures  # matplotlib: loaded when a figure is drawn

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


@keywords
def compare_with_simulation(plant, friction=None, *, prediction, rate=None, inputs=None,
                            x0=None, duration=None, dt=1e-3, outputs=None) -> SimulatedCycle:
    """Measure the settled limit cycle in the reference simulator, for a prediction.

    One run of :func:`toolkit.simulation.simulator.simulate` from ``x0``, long enough to
    hold several orbits; the period, peak-to-peak of every output and stuck fraction are
    measured over its last whole orbit (``prediction.events_per_period`` stick onsets),
    which is the statistic :func:`~toolkit.analysis.limitcycle.predict_limit_cycle`
    returns. A window shorter than one orbit (the
    paper's 35-40 s of a run from rest) is a different statistic.

    Parameters
    ----------
    plant : control.StateSpace or TelescopeModel
        The loop the prediction was made for (toolkit convention: inputs ``friction``,
        outputs ``velocity``), or a model with ``.plant`` and ``.friction``. A model
        whose controller is sampled (``controller = "sampled"``) is run by its sampled
        servo (:meth:`~toolkit.models.telescope.TelescopeModel.track` from rest: the
        controller sampled with its hold and delay), so that the continuous loop's exact
        orbit is measured against the sampled loop (``SimulatedCycle.simulator``); its
        ``friction`` must be the model's own, ``inputs`` the rate alone and ``x0`` None.
    friction : Karnopp, optional
        The law (the simulator reads its band ``vc``); default the model's.
    prediction : LimitCycle
        An existing exact cycle (``method="exact"``): it gives the events per period
        and the period that sets the default duration.
    rate : float, optional
        The tracking rate of the prediction, rad/s (> 0), for the plant's input
        ``rate``; the same as ``inputs={"rate": rate}`` (not both).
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

    See Also
    --------
    toolkit.analysis.limitcycle.predict_limit_cycle : the prediction compared.
    SimulatedCycle.relative_errors : another prediction's errors against the cycle.

    Notes
    -----
    The simulator locates its events inside its steps (the default, ``events=True``);
    the period and peak-to-peak are read at its output samples, so they carry errors of
    up to about ``dt / period``; ``settling`` (the change from the previous orbit)
    shows whether the start-up transient has died out.

    References
    ----------
    .. [1] W. Gawronski and B. Parvin, "Radiotelescope low rate tracking using dither",
       JPL / AIAA 1997, section II and Fig. 4 (the stick-slip cycle at 0.3 mdeg/s,
       simulated with eq. 1, 4-7).
    """
    servo_axis = plant if getattr(plant, "controller", "continuous") == "sampled" else None
    plant, friction = model_parts(plant, friction)
    inputs = with_rate(inputs, rate=rate)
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
    # imported here, as in the old toolkit.limitcycle: a prediction does not load the
    # simulator, only this comparison does
    if servo_axis is not None:
        res = _sampled_run(servo_axis, friction, inputs=inputs, x0=x0, duration=duration,
                           dt=dt)
    else:
        from toolkit.simulation.simulator import simulate

        res = simulate(plant, friction, duration=duration, dt=dt, inputs=inputs, x0=x0)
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
    out.simulator = "sampled" if servo_axis is not None else "continuous"
    err = out.relative_errors(prediction)
    out.period_error = err["period"]
    out.peak_to_peak_error = err["peak_to_peak"]
    out.stuck_fraction_error = err["stuck_fraction"]
    return out


def _sampled_run(model, friction, *, inputs, x0, duration, dt):
    """The sampled servo's run of ``model`` from rest (its ``track``: the controller
    sampled at its rate with its delay and hold, the mechanics integrated exactly between
    samples) for :func:`compare_with_simulation`."""
    if x0 is not None:
        raise check.ParameterError(
            "x0", "x0 must be None for an axis whose controller is sampled: its run starts "
                  "from rest (the controller's states are not the plant's)")
    extra = sorted(set(inputs) - {"rate"})
    if extra or "rate" not in inputs:
        raise check.ParameterError(
            "inputs", f"inputs must hold the tracking rate alone for an axis whose "
                      f"controller is sampled, got {sorted(inputs)}")
    if friction is not model.friction:
        raise check.ParameterError(
            "friction", "friction must be the axis's own for an axis whose controller is "
                        "sampled (its sampled run uses the model's law)")
    return model.track(float(inputs["rate"]), duration=duration, dt=dt, start="rest")
