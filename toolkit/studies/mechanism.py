"""What sets the pointing error left by a dither: the candidate mechanisms of Fig. 8.

The paper [1]_ (section IV, Fig. 8) finds by simulation that the maximum cross-elevation
error over 35-40 s of a run from rest, tracking at 0.3 mdeg/s with a 30 Hz dither, is
smallest at 0.18 deg/s (0.08 mdeg; 0.014 mdeg in elevation) and grows again above it.
This module sets each candidate mechanism's prediction of that curve beside the
reference simulator's, for any axis model (:class:`toolkit.models.telescope.TelescopeModel`):

``leakage``
    The dither's own path to the pointing through the friction-free linear loop,
    ``|H_d->y(j w0)| d0`` (linear in the amplitude: the only candidate that rises with
    it). Checked against the simulator with the friction removed (Coulomb torque
    1e-9 of the model's), which must agree to the step's accuracy.
``harmonic``
    The friction torque's own square wave at the wheel (odd harmonics of
    ``4 Tc / pi``, once the dither reverses the wheel every period), through
    ``H_f->y``: independent of the amplitude above the quench.
``transient``
    The start-up error of eq. 15: the averaged friction is a viscous gain
    ``k = -2 Tc / (pi a)`` on the slow motion (eq. 13-14, ``a`` the wheel's dither
    amplitude), which moves the slow poles; the error of the first breakaway from rest
    decays with the slowest pole until the window. Two estimates: the design's
    (:func:`toolkit.design.selection.select_dither`, ``transient``) and the averaged linear system
    (:func:`toolkit.linear.averaged.averaged_system`) run from rest through the window.
``sticking``
    Residual sticking at the wheel's reversals: the simulator's stuck fraction and
    longest hold in the window. A dither too weak to reverse the wheel without
    sticking leaves stick-slip, whose error falls steeply with the amplitude.
``sensor noise``
    Tachometer noise or quantisation enters the rate loop exactly where the dither does
    (the rate error is ``n (u + d) - (w_m + noise)``), so its error is
    ``|H_d->y| noise / n`` at the noise frequency, independent of the dither amplitude:
    it can raise the floor of Fig. 8, never make an optimum. :func:`noise_needed` gives
    the rate noise (azimuth) the loop would need to produce a given error at its most
    sensitive frequency.

Conventions: amplitudes are commanded azimuth rate amplitudes (rad/s), errors maxima of
the absolute value over the window (rad); SI throughout. Every run is one of the paper's
protocol, :data:`toolkit.simulation.protocol.PAPER_RUN` (40 s from rest, the dither switched on at
t = 0, window 35-40 s), at the sweep's amplitudes.

References
----------
.. [1] W. Gawronski and B. Parvin, "Radiotelescope low rate tracking using dither",
   JPL / AIAA 1997, eq. 12-15 (smooth image, averaged system), section IV, Figs. 8-10.
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass, field

import numpy as np

from toolkit.calibration.paper import GEAR_STIFFNESSES, PAPER, TRUCK_STIFFNESSES
from toolkit.core import checks as check
from toolkit.core import summary as _summary
from toolkit.core.signature import keywords
from toolkit.core.units import DEG, MDEG
from toolkit.design.selection import DesignSettings, DitherPredictor
from toolkit.friction.dither import Dither
from toolkit.friction.karnopp import Karnopp
from toolkit.linear.averaged import as_loop, averaged_system
from toolkit.models.telescope import from_toml, gbt, gbt_soft_drive
from toolkit.simulation.protocol import PAPER_RUN
from toolkit.simulation.simulator import simulate_batch
from toolkit.simulation.steps import resolving_step

__all__ = ["MechanismStudy", "mechanism_study", "leakage_gain", "noise_needed",
           "leakage_sensitivity", "fig8_scan", "report", "model_arguments", "model_of",
           "main", "POINTING", "FRICTIONLESS", "SENSITIVITY_CHANGES", "STUDY_AMPLITUDES_DEG_S"]

#: pointing outputs studied
POINTING = ("cross_elevation_error", "elevation_error")
#: Coulomb torque of the "friction-free" runs, as a fraction of the model's
FRICTIONLESS = 1e-9


@keywords
def leakage_gain(model, *, frequency: float) -> dict:
    """``|H_d->y(j 2 pi f)|`` of the friction-free loop for the pointing outputs and the
    wheel rate (rad per rad/s of commanded dither; the wheel rate in rad/s per rad/s).

    Parameters
    ----------
    model : TelescopeModel or control.StateSpace
        A plant following docs/conventions.md with a ``dither`` input.
    frequency : float
        Hz, > 0.

    Returns
    -------
    dict
        Output name -> gain; ``"velocity"`` is the wheel rate.

    See Also
    --------
    noise_needed, leakage_sensitivity
    """
    f = check.positive("frequency", frequency)
    loop = as_loop(model)
    outs = ["velocity"] + [o for o in POINTING if o in loop.outputs]
    H = loop.freqresp([2.0 * math.pi * f], ["dither"], outs)[0, :, 0]
    return {o: float(abs(h)) for o, h in zip(outs, H, strict=True)}


@keywords
def noise_needed(model, *, error: float, output: str = "cross_elevation_error",
                 f_lo: float = 0.01, f_hi: float = 100.0) -> tuple[float, float]:
    """Smallest sinusoidal rate noise at the rate-loop input (azimuth rad/s amplitude,
    the coordinate of the dither) that leaves ``error`` (rad) on ``output``, and the
    frequency (Hz) where the loop is most sensitive (the maximum of ``|H_d->y|`` on a
    log grid of 2000 points in [f_lo, f_hi]).

    Parameters
    ----------
    model : TelescopeModel or control.StateSpace
        A plant with a ``dither`` input.
    error : float
        The pointing error to explain, rad.
    output : str
        The pointing output.
    f_lo, f_hi : float
        The frequencies searched, Hz.

    See Also
    --------
    leakage_gain
    """
    err = check.positive("error", error)
    loop = as_loop(model)
    f = np.geomspace(check.positive("f_lo", f_lo), check.positive("f_hi", f_hi), 2000)
    H = np.abs(loop.freqresp(2.0 * math.pi * f, ["dither"], [output])[:, 0, 0])
    i = int(np.argmax(H))
    return err / float(H[i]), float(f[i])


@keywords
def leakage_sensitivity(model, *, changes, frequency: float = 30.0) -> list[dict]:
    """How parameter changes move the dither path at ``frequency`` (Hz).

    Each row gives the factors on the cross-elevation leakage and on the wheel's dither
    rate (the delivery, which sets the amplitude at which the dither frees the wheel),
    their ratio (the leakage at a fixed wheel motion) and the elevation/cross-elevation
    leakage ratio.

    Parameters
    ----------
    model : TelescopeModel
        The axis.
    changes : sequence of dict
        Parameter overrides (SI, by name; see :data:`toolkit.models.schema.SCHEMA`).
    frequency : float
        Dither frequency, Hz.

    See Also
    --------
    leakage_gain, fig8_scan
    """
    g0 = leakage_gain(model, frequency=frequency)
    rows = []
    for ch in changes:
        g = leakage_gain(model.with_values(**ch), frequency=frequency)
        x = g["cross_elevation_error"] / g0["cross_elevation_error"]
        v = g["velocity"] / g0["velocity"]
        rows.append({"change": dict(ch), "leakage": x, "delivery": v,
                     "leakage_per_wheel_motion": x / v,
                     "el_over_xel": g["elevation_error"] / g["cross_elevation_error"]})
    return rows


@keywords
@dataclass(repr=False)
class MechanismStudy(_summary.Summary):
    """Predictions of each candidate mechanism beside the simulated Fig. 8 curve.

    Arrays have one entry per amplitude (rad/s); errors are rad, maxima over ``window``.

    Parameters
    ----------
    amplitudes, frequency, rate, window, dt, dt_frictionless, simulated, stuck_fraction
        The attributes of the same names.
    longest_stuck, frictionless, leakage, harmonic, design_transient, design_total
        The attributes of the same names.
    averaged_transient, undithered, gains
        The attributes of the same names.

    Attributes
    ----------
    amplitudes : numpy.ndarray
    frequency, rate : float
        Dither frequency (Hz) and tracking rate (rad/s, azimuth).
    window : tuple of float
    dt, dt_frictionless : float
        Steps of the runs with friction and without, s.
    simulated : dict
        Output -> simulated maximum error with friction.
    stuck_fraction, longest_stuck : numpy.ndarray
        Fraction of window steps stuck, and the longest hold, s.
    frictionless : dict
        Output -> simulated maximum error with the friction removed.
    leakage : dict
        Output -> ``|H_d->y| d0`` (linear, friction-free).
    harmonic, design_transient, design_total : numpy.ndarray
        The design's friction-harmonic leakage, start-up remainder and total prediction
        of the cross-elevation error (NaN where the averaging does not apply).
    averaged_transient : dict
        Output -> max over the window of the averaged system (eq. 15) run from rest
        (NaN where it does not apply).
    undithered : dict
        Output -> maximum error of the same run without dither.
    gains : dict
        :func:`leakage_gain` at ``frequency``.
    """

    amplitudes: np.ndarray
    frequency: float
    rate: float
    window: tuple
    dt: float
    dt_frictionless: float
    simulated: dict
    stuck_fraction: np.ndarray
    longest_stuck: np.ndarray
    frictionless: dict
    leakage: dict
    harmonic: np.ndarray
    design_transient: np.ndarray
    design_total: np.ndarray
    averaged_transient: dict
    undithered: dict
    gains: dict = field(default_factory=dict)

    def _summary(self):
        x = POINTING[0]
        return (f"MechanismStudy: max errors over {self.window[0]:g}-{self.window[1]:g} s, "
                f"{self.amplitudes.size} amplitudes at {self.frequency:g} Hz", [
                    ("tracking rate", self.rate, "mdeg/s"),
                    ("dither amplitudes", self.amplitudes, "deg/s"),
                    ("simulated max |cross-el|", self.simulated[x], "mdeg"),
                    ("leakage max |cross-el|", self.leakage[x], "mdeg"),
                    ("design total max |cross-el|", self.design_total, "mdeg"),
                    ("smallest simulated at", self.best_amplitude, "deg/s"),
                    ("without dither, max |cross-el|", self.undithered[x], "mdeg"),
                    ("step", self.dt, "ms")])

    @property
    def best_amplitude(self) -> float:
        """Amplitude of the smallest simulated cross-elevation error, rad/s."""
        return float(self.amplitudes[int(np.argmin(self.simulated["cross_elevation_error"]))])

    def table(self, *, unit_error: str = "udeg") -> str:
        """The study as a Markdown table (amplitudes in deg/s).

        Parameters
        ----------
        unit_error : str
            Unit of the errors, ``"udeg"`` or ``"mdeg"``.
        """
        check.choice("unit_error", unit_error, ("udeg", "mdeg"))
        ue = MDEG * (1e-3 if unit_error == "udeg" else 1.0)
        x, e = POINTING
        head = ("| amplitude (deg/s) | simulated xel | simulated el | stuck fraction | "
                "longest hold (ms) | friction-free xel (sim.) | leakage xel (linear) | "
                "friction harmonics xel | eq. 15 transient xel (design) | "
                "eq. 15 transient xel (averaged run) | design total xel |")
        lines = [head, "|" + "---|" * 11]

        def fmt(v):
            return "n/a" if not np.isfinite(v) else f"{v / ue:.4g}"

        for i, a in enumerate(self.amplitudes):
            lines.append(
                f"| {a / DEG:.3f} | {fmt(self.simulated[x][i])} | {fmt(self.simulated[e][i])}"
                f" | {self.stuck_fraction[i]:.4f} | {1e3 * self.longest_stuck[i]:.2f} | "
                f"{fmt(self.frictionless[x][i])} | {fmt(self.leakage[x][i])} | "
                f"{fmt(self.harmonic[i])} | {fmt(self.design_transient[i])} | "
                f"{fmt(self.averaged_transient[x][i])} | {fmt(self.design_total[i])} |")
        return "\n".join(lines) + "\n"


def _frictionless(friction):
    Tc = friction.Tc * FRICTIONLESS
    return Karnopp(Tc, Tc * friction.ratio, friction.vc)


def _averaged_transient(model, d0, frequency, rate, window, duration) -> dict:
    """Max |y| over the window of the averaged system (eq. 15) run from rest, with the
    rate command on from t = 0 (the averaging assumes the dither in place from the
    start, as the protocol switches it on: a ramp-in would not be modelled)."""
    import control as ct  # python-control: heavy, only for this estimate

    av = averaged_system(model.plant, model.friction, Dither(d0, frequency), rate=rate)
    if not av.valid:
        return {o: math.nan for o in POINTING}
    sys = av.sys[list(POINTING), "rate"]
    t = np.arange(0.0, duration + 1e-9, 0.005)
    res = ct.forced_response(sys, t, rate * np.ones_like(t))
    y = np.atleast_2d(res.outputs)
    sel = (t >= window[0]) & (t <= window[1])
    return {o: float(np.abs(y[k, sel]).max()) for k, o in enumerate(POINTING)}


@keywords
def mechanism_study(model, *, amplitudes, rate: float | None = None,
                    frequency: float = 30.0, dt: float | None = None,
                    workers: int = 2) -> MechanismStudy:
    """Run every candidate mechanism's prediction and the reference simulator.

    Parameters
    ----------
    model : toolkit.models.telescope.TelescopeModel
        Any axis model (the plant and its friction law).
    amplitudes : array_like
        Commanded dither amplitudes, rad/s (azimuth rate), > 0.
    rate : float, optional
        Tracking rate, rad/s (azimuth); default the paper's 0.3 mdeg/s.
    frequency : float
        Dither frequency, Hz (default the paper's 30 Hz).
    dt : float, optional
        Simulator step, s; default the step that resolves every dither of the sweep
        (:func:`toolkit.simulation.steps.resolving_step`).
    workers : int
        Simulator threads.

    Returns
    -------
    MechanismStudy

    See Also
    --------
    report : the study as Markdown.
    fig8_scan : the simulated curve under parameter changes.
    """
    P = PAPER_RUN
    amps = np.sort(np.unique(check.finite_array("amplitudes", amplitudes,
                                                positive_=True).ravel()))
    rate = P.rate if rate is None else check.positive("rate", rate)
    f0 = check.positive("frequency", frequency)
    inputs = [{"rate": rate, "dither": P.dither(amplitude=a, frequency=f0)} for a in amps]
    free = _frictionless(model.friction)
    # the batches' own choice (the shortest resolving step), made once and reported
    dt_used = dt if dt is not None else min(
        resolving_step(model.plant, model.friction, inputs=u)[0] for u in inputs)
    dt0 = dt if dt is not None else min(
        resolving_step(model.plant, free, inputs=u)[0] for u in inputs)
    cases = [{"inputs": {"rate": rate}}] + [{"inputs": u} for u in inputs]
    S = simulate_batch(model.plant, cases, P.duration, dt=dt_used, friction=model.friction,
                       summary=P.window, workers=workers)
    S0 = simulate_batch(model.plant, [{"inputs": u} for u in inputs], P.duration, dt=dt0,
                        friction=free, summary=P.window, workers=workers)
    gains = leakage_gain(model, frequency=f0)
    pred = DitherPredictor(model, rate=rate,
                           settings=DesignSettings(transient_time=P.transient_time))
    grid = pred.evaluate(amps, f0)
    valid = grid.predicted[0]
    nan = np.full(amps.shape, math.nan)
    av = [_averaged_transient(model, a, f0, rate, P.window, P.duration) for a in amps]
    return MechanismStudy(
        amplitudes=amps, frequency=f0, rate=rate, window=P.window, dt=float(dt_used),
        dt_frictionless=float(dt0),
        simulated={o: S.max_abs(o)[1:] for o in POINTING},
        stuck_fraction=S.stuck_fraction[1:], longest_stuck=S.longest_stuck[1:],
        frictionless={o: S0.max_abs(o) for o in POINTING},
        leakage={o: gains[o] * amps for o in POINTING},
        harmonic=np.where(valid, grid.harmonic_leakage[0], nan),
        design_transient=np.where(valid, grid.transient[0], nan),
        design_total=np.where(valid, grid.cross_elevation_error[0], nan),
        averaged_transient={o: np.array([d[o] for d in av]) for o in POINTING},
        undithered={o: float(S.max_abs(o)[0]) for o in POINTING}, gains=gains)


#: parameter changes whose effect on the dither path :func:`main` tabulates (SI)
SENSITIVITY_CHANGES = (
    {"rate_bandwidth": 1.0}, {"rate_bandwidth": 3.0}, {"truck_stiffness": 2e9},
    {"truck_stiffness": 5e9}, {"truck_stiffness": 2e10}, {"gear_stiffness": 3e8},
    {"mode_frequency": [1.2, 1.9, 3.4, 10.0]},
    {"rate_bandwidth": 3.0, "truck_stiffness": 5e9},
)
#: the amplitudes of :func:`main`'s sweep, deg/s
STUDY_AMPLITUDES_DEG_S = (0.06, 0.09, 0.12, 0.15, 0.18, 0.21, 0.24, 0.27, 0.36, 0.54, 0.8)


@keywords
def report(model, *, amplitudes_deg_s=STUDY_AMPLITUDES_DEG_S, changes=SENSITIVITY_CHANGES,
           paper: bool = True) -> str:
    """The study of ``model`` as Markdown: the Fig. 8 table, the leakage gains, the noise
    that would be needed, and (for ``changes``) the sensitivity of the dither path.

    Parameters
    ----------
    model : TelescopeModel
        The axis.
    amplitudes_deg_s : sequence of float
        Dither amplitudes of the study, deg/s.
    changes : sequence of dict
        Parameter overrides whose effect on the dither path is tabulated (SI).
    paper : bool
        Also the factors by which the model's leakage would have to grow to give the
        paper's 0.08 and 0.014 mdeg at 0.18 deg/s.

    See Also
    --------
    mechanism_study, leakage_sensitivity, noise_needed
    """
    st = mechanism_study(model, amplitudes=np.asarray(amplitudes_deg_s, dtype=float) * DEG)
    g = st.gains
    x, e = POINTING
    out = [f"Model: {model.name}; tracking at {st.rate / MDEG:g} mdeg/s, {st.frequency:g} Hz "
           f"sine dither {PAPER_RUN.ramp_text()}, window {st.window[0]:g}-{st.window[1]:g} s; "
           f"simulator step {st.dt * 1e3:.4g} ms (friction-free runs "
           f"{st.dt_frictionless * 1e3:.4g} ms). Errors in udeg (1 udeg = 0.001 mdeg).",
           "", st.table(),
           f"Without dither: max cross-elevation error {st.undithered[x] / MDEG:.4g} mdeg, "
           f"max elevation error {st.undithered[e] / MDEG:.4g} mdeg. Smallest simulated "
           f"cross-elevation error at {st.best_amplitude / DEG:.3f} deg/s.", "",
           f"Leakage gains at {st.frequency:g} Hz (friction-free loop): cross-elevation "
           f"{g[x] * 1e6:.4g} urad per rad/s of dither, elevation {g[e] * 1e6:.4g} urad "
           f"per rad/s (elevation/cross-elevation {g[e] / g[x]:.3g}); wheel rate "
           f"{g['velocity']:.4g} rad/s per rad/s."]
    n_x, f_x = noise_needed(model, error=PAPER["cross_elevation_max_dither_mdeg"] * MDEG)
    out += ["", f"Sensor noise: a rate noise at the rate-loop input of {n_x / DEG:.4g} deg/s "
            f"(azimuth) at {f_x:.3g} Hz, the loop's most sensitive frequency, would be "
            f"needed to leave 0.08 mdeg of cross-elevation error, independent of the "
            f"dither amplitude."]
    if paper:
        d = PAPER["dither_amplitude_deg_s"] * DEG
        fx = PAPER["cross_elevation_max_dither_mdeg"] * MDEG / (g[x] * d)
        fe = PAPER["elevation_max_dither_mdeg"] * MDEG / (g[e] * d)
        out += ["", f"Paper at 0.18 deg/s: 0.08 mdeg cross-elevation, 0.014 mdeg elevation "
                f"(ratio {0.014 / 0.08:.3g}). For leakage to be that error the model's "
                f"cross-elevation leakage would have to be {fx:.3g} x larger and its "
                f"elevation leakage {fe:.3g} x larger."]
    if changes:
        out += ["", "| change (SI) | leakage xel | wheel dither rate | leakage per wheel "
                "motion | el/xel leakage |", "|---|---|---|---|---|"]
        for r in leakage_sensitivity(model, changes=changes, frequency=st.frequency):
            ch = ", ".join(f"{k} = {v}" for k, v in r["change"].items())
            out.append(f"| {ch} | {r['leakage']:.3g} x | {r['delivery']:.3g} x | "
                       f"{r['leakage_per_wheel_motion']:.3g} x | {r['el_over_xel']:.3g} |")
    return "\n".join(out) + "\n"


@keywords
def fig8_scan(model, *, changes, amplitudes_deg_s=STUDY_AMPLITUDES_DEG_S,
              frequency: float = 30.0, rate: float | None = None) -> list[dict]:
    """The simulated Fig. 8 curve of ``model`` with each of ``changes`` (dicts of
    parameter overrides, SI): per change, the amplitude (deg/s) of the smallest maximum
    cross-elevation error over the window, that error, and the maximum cross-elevation
    and elevation errors at the amplitude nearest 0.18 deg/s (mdeg), with the
    drive-chain modes (frequencies above 10 Hz of the friction-free closed loop, Hz).
    Runs of the paper's protocol (:data:`toolkit.simulation.protocol.PAPER_RUN`).

    Parameters
    ----------
    model : TelescopeModel
        The axis.
    changes : sequence of dict
        Parameter overrides, SI.
    amplitudes_deg_s : sequence of float
        Dither amplitudes, deg/s.
    frequency : float
        Dither frequency, Hz.
    rate : float, optional
        Tracking rate, rad/s; default the paper's 0.3 mdeg/s.

    See Also
    --------
    mechanism_study, leakage_sensitivity
    """
    P = PAPER_RUN
    amps = np.asarray(amplitudes_deg_s, dtype=float)
    check.finite_array("amplitudes_deg_s", amps, positive_=True)
    rate = P.rate if rate is None else check.positive("rate", rate)
    j = int(np.argmin(np.abs(amps - P.amplitude / DEG)))
    rows = []
    for ch in changes:
        m = model.with_values(**ch)
        cases = [{"inputs": {"rate": rate,
                             "dither": P.dither(amplitude=a * DEG, frequency=frequency)}}
                 for a in amps]
        S = simulate_batch(m.plant, cases, P.duration, dt=P.dt_dither, friction=m.friction,
                           summary=P.window)
        x = S.max_abs("cross_elevation_error") / MDEG
        e = S.max_abs("elevation_error") / MDEG
        p = m.margins().poles
        f = np.sort(np.abs(p[p.imag > 0]) / (2.0 * math.pi))
        i = int(np.argmin(x))
        rows.append({"change": dict(ch), "best_amplitude": float(amps[i]),
                     "minimum": float(x[i]), "at_018": float(x[j]), "el_at_018": float(e[j]),
                     "drive_modes": tuple(float(v) for v in f[f > 10.0])})
    return rows


def _overrides(items) -> dict:
    """``NAME=VALUE`` (SI; a comma-separated list for a per-mode parameter) -> dict."""
    out = {}
    for it in items or ():
        name, _, val = it.partition("=")
        try:
            vals = [float(v) for v in val.split(",")]
        except ValueError:
            raise check.ParameterError("--set", f"--set {it!r}: expected NAME=VALUE in SI "
                                                f"(a comma-separated list per mode)") from None
        out[name.strip()] = vals if len(vals) > 1 else vals[0]
    return out


@keywords
def model_arguments(ap, *, default: str = "gbt") -> None:
    """Add the command-line options that choose an axis model to the parser ``ap``:
    ``--config FILE.toml``, ``--model {gbt,gbt-soft-drive}`` (default ``default``) and
    ``--set NAME=VALUE`` (repeatable); :func:`model_of` builds the model they name.

    Parameters
    ----------
    ap : argparse.ArgumentParser
        The parser.
    default : str
        The built-in model without ``--config``.

    See Also
    --------
    model_of
    """
    ap.add_argument("--config", metavar="FILE.toml",
                    help="an axis file (instead of a built-in model)")
    ap.add_argument("--model", choices=("gbt", "gbt-soft-drive", "gbt-dithered"),
                    default=default,
                    help=f"the built-in model without --config: gbt (every target of the "
                    f"paper) or gbt-soft-drive (compliant drives, the undithered-only "
                    f"calibration; gbt-dithered is the old name of gbt); default {default}")
    ap.add_argument("--set", action="append", metavar="NAME=VALUE",
                    help="override a parameter (SI; a comma-separated list per mode)")


@keywords
def model_of(args) -> tuple:
    """The model of the options of :func:`model_arguments` and the overrides (dict).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options.

    See Also
    --------
    model_arguments
    """
    if args.config is not None:
        model = from_toml(args.config)
    else:
        model = gbt_soft_drive() if args.model == "gbt-soft-drive" else gbt()
    over = _overrides(args.set)
    return (model.with_values(**over) if over else model), over


@keywords
def main(argv=None) -> int:
    """``python -m toolkit.studies.mechanism [--config FILE | --model NAME] [--set NAME=VALUE ...]
    [--scan]``: print :func:`report` for a built-in GBT-like model (or an axis file), or with
    ``--scan`` the Fig. 8 curve over the truck and gear stiffnesses of the GBT
    calibration's stage C (:func:`fig8_scan`).

    Parameters
    ----------
    argv : list of str, optional
        The command line (default ``sys.argv[1:]``).
    """
    ap = argparse.ArgumentParser(prog="python -m toolkit.studies.mechanism",
                                 description="What sets the pointing error a dither "
                                 "leaves (the paper's Fig. 8), mechanism by mechanism.")
    model_arguments(ap)
    ap.add_argument("--scan", action="store_true",
                    help="scan the truck and gear stiffnesses of the calibration's stage C")
    args = ap.parse_args(argv)
    model, over = model_of(args)
    if args.scan:
        changes = [{"truck_stiffness": kt, "gear_stiffness": kg}
                   for kt in TRUCK_STIFFNESSES for kg in GEAR_STIFFNESSES]
        print("| truck_stiffness (N m/rad) | gear_stiffness (N m/rad) | drive modes (Hz) | "
              "Fig. 8 optimum (deg/s) | its max xel (mdeg) | max xel at 0.18 deg/s (mdeg) | "
              "max el at 0.18 deg/s (mdeg) |\n|---|---|---|---|---|---|---|")
        for r in fig8_scan(model, changes=changes):
            print(f"| {r['change']['truck_stiffness']:.3g} | {r['change']['gear_stiffness']:.3g}"
                  f" | {', '.join(f'{v:.1f}' for v in r['drive_modes'])} | "
                  f"{r['best_amplitude']:.3f} | {r['minimum']:.4f} | {r['at_018']:.4f} | "
                  f"{r['el_at_018']:.4f} |", flush=True)
        return 0
    print(report(model, paper=args.config is None and not over,
                 changes=SENSITIVITY_CHANGES if args.config is None else ()), end="")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
