"""The error budget of a tracking axis: the pointing error split by its sources.

A servo engineer reviews a dither design against an error budget: what the friction
leaves, what the dither leaks, what the encoder's quantisation, the rate sensor's noise
and the wind add. :func:`error_budget` simulates the parts, each as the difference of
two runs that differ by that source alone (the same step, start and seed), in the
order the sources are added:

====================  ====================================================================
part                  simulated as
====================  ====================================================================
``dither``            the dither's response through the friction-free loop (its leakage:
                      fundamental and harmonics of the waveform as the loop passes them)
``friction``          the run with friction (and the dither, if any) minus that leakage:
                      the limit cycle, or what the dither leaves of it
``quantisation``      the run with the encoder's resolution minus the run without
``sensor_noise``      then adding the rate sensor's noise
``wind``              then adding the wind
====================  ====================================================================

so that the parts add up to the total error exactly. Each part has its rms and its
largest absolute value over the window; ``rms_predicted`` is the linear prediction where
linear theory gives one: the dither's response from the waveform's Fourier series
through the friction-free loop (for a sampled controller the discrete loop at the
sampling instants, the held dither included), and the wind and the noise from their
spectra (:func:`toolkit.models.servo_predict.predicted_rms`), and the quantisation
from the uniform white model of the encoder's rounding, variance ``res^2 / 12`` per
sample, through the loop from the encoder reading
(:func:`toolkit.models.servo_predict.quantisation_rms`, its assumption and its measured
ratios to the simulated part stated there: it gave 2 to 28 times the simulated part
on the example axes, an estimate on the safe side). The friction's part is nonlinear
(the stick-slip cycle); its prediction is None.

Parts are of one output, the cross-elevation error by default (the pointing error the
design bounds), rad.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from toolkit.core import checks as check
from toolkit.core import summary as _summary
from toolkit.core.signature import keywords
from toolkit.models import servo, servo_predict, servo_track

__all__ = ["SOURCES", "BudgetPart", "ErrorBudget", "error_budget", "predicted_budget",
           "dither_rms"]

#: the sources of the budget, in the order of :mod:`toolkit.models.budget`'s table
SOURCES = ("friction", "dither", "quantisation", "sensor_noise", "wind")
#: the stuck share of the budget's window (in the run without the encoder's rounding)
#: above which the wheels count as sticking and slipping: the quantisation's part is
#: then not predicted linearly (:func:`toolkit.models.servo_predict.quantisation_verdict`)
STICK_SLIP_FRACTION = 0.5

#: harmonics of a square or triangle dither summed in its prediction (odd ones; the
#: square wave's 199th carries 0.5 % of its fundamental's amplitude)
HARMONICS = 199


@keywords
@dataclass(frozen=True)
class BudgetPart:
    """One source's part of the error.

    Parameters
    ----------
    source, included, rms_simulated, max_simulated, rms_predicted, note
        The attributes of the same names.

    Attributes
    ----------
    source : str
        One of :data:`SOURCES`.
    included : bool
        Whether the axis (or the run) has this source at all.
    rms_simulated, max_simulated : float or None
        Rms and largest absolute value of the part over the window, rad (None: not
        simulated).
    rms_predicted : float or None
        Its linear prediction, rad (None where linear theory gives none).
    note : str
        How the part was obtained.
    """

    source: str
    included: bool
    rms_simulated: float | None
    max_simulated: float | None
    rms_predicted: float | None
    note: str = ""

    def as_dict(self) -> dict:
        """The part as a JSON-ready mapping (values in rad)."""
        return {"included": self.included, "rms_simulated": self.rms_simulated,
                "max_simulated": self.max_simulated, "rms_predicted": self.rms_predicted,
                "note": self.note}


@keywords
@dataclass(frozen=True, repr=False)
class ErrorBudget(_summary.Summary):
    """The error budget of a run: one :class:`BudgetPart` per source.

    Parameters
    ----------
    output, window, parts, total_rms, total_max
        The attributes of the same names.

    Attributes
    ----------
    output : str
        The output whose error is split (``"cross_elevation_error"``).
    window : tuple of float
        The statistics window, s (None: no simulation).
    parts : dict of str to BudgetPart
        By source, :data:`SOURCES` in order.
    total_rms, total_max : float or None
        The total error's rms and largest absolute value over the window, rad.
    """

    output: str
    window: tuple | None
    parts: dict = field(default_factory=dict)
    total_rms: float | None = None
    total_max: float | None = None

    def as_dict(self) -> dict:
        """The budget keyed by source, as ``error_budget`` of the command line's JSON."""
        return {k: p.as_dict() for k, p in self.parts.items()}

    def table(self, *, unit: str = "mdeg") -> str:
        """The budget as a text table, angles in ``unit``.

        Parameters
        ----------
        unit : str
            An angle unit of :data:`toolkit.core.units.UNITS` (``"mdeg"``, ``"arcsec"``).
        """
        from toolkit.core.units import UNITS

        f = UNITS[unit][1]

        def cell(x):
            return "-" if x is None else f"{x / f:.4g}"

        head = (f"{'source':<20}{'rms simulated':>15}{'max simulated':>15}"
                f"{'rms predicted':>15}   [{unit}]")
        lines = [f"error budget of the {self.output.replace('_', ' ')}", head,
                 "-" * len(head)]
        for p in self.parts.values():
            name = p.source + ("" if p.included else " (none)")
            lines.append(f"{name:<20}{cell(p.rms_simulated):>15}{cell(p.max_simulated):>15}"
                         f"{cell(p.rms_predicted):>15}")
        lines.append(f"{'total':<20}{cell(self.total_rms):>15}{cell(self.total_max):>15}")
        for p in self.parts.values():  # the parts linear theory does not predict, and why
            if p.included and p.rms_predicted is None and "not predicted linearly" in p.note:
                lines.append(f"{p.source}: {p.note.split('predicted: ', 1)[-1]}")
        return "\n".join(lines)

    def _summary(self):
        rows = [(f"{p.source} rms", p.rms_simulated, "mdeg") for p in self.parts.values()]
        rows.append(("total rms", self.total_rms, "mdeg"))
        return f"ErrorBudget of the {self.output}", rows


def _waveform_harmonics(dither) -> list[tuple[int, float]] | None:
    """(harmonic, amplitude) of a periodic dither's Fourier series (None: gaussian)."""
    a = dither.amplitude
    if dither.waveform == "sine":
        return [(1, a)]
    if dither.waveform == "square":
        return [(h, 4 * a / (math.pi * h)) for h in range(1, HARMONICS + 1, 2)]
    if dither.waveform == "triangle":
        return [(h, 8 * a / (math.pi * h) ** 2) for h in range(1, HARMONICS + 1, 2)]
    return None


@keywords
def dither_rms(model, dither, *, output: str = "cross_elevation_error",
               substeps: int = 16) -> float | None:
    """The linear prediction of the rms of a dither's steady response in ``output``.

    Through the friction-free loop: the continuous one for a continuous controller; for
    a sampled one the discrete loop (:func:`toolkit.models.servo.sampled_systems`), the
    dither read and held at the sample rate, and the mechanics' response between the
    samples at ``substeps`` instants of each period. The sum over the waveform's
    harmonics of ``|H(h f)|^2 a_h^2 / 2``.

    Parameters
    ----------
    model : toolkit.models.telescope.TelescopeModel
        The axis.
    dither : toolkit.friction.dither.Dither
        The dither (sine, square or triangle; gaussian: None).
    output : str
        The output, one of :data:`toolkit.models.schema.OUTPUTS`.
    substeps : int
        Instants per sample period the sampled loop's mean square is taken at (those of
        a run whose step is ``Ts / substeps`` give its rms exactly).

    Returns
    -------
    float or None
        Rad (the output's unit).
    """
    from toolkit.linear.freqresp import frequency_response
    from toolkit.models.schema import OUTPUTS

    check.choice("output", output, OUTPUTS)
    harm = _waveform_harmonics(dither)
    if harm is None:
        return None
    h = np.array([k for k, _ in harm], float)
    amp = np.array([a for _, a in harm])
    w = 2 * math.pi * dither.frequency * h
    k = OUTPUTS.index(output)
    if model.controller == "sampled":
        return _sampled_dither_rms(model, w, amp, k, substeps)
    H = frequency_response(model._A, model._B[:, 2:3], model._C[k:k + 1], w)[:, 0, 0]
    return float(math.sqrt(0.5 * np.sum((np.abs(H) * amp) ** 2)))


def _sampled_dither_rms(model, w, amp, k, substeps):
    """The rms over all times of the sampled loop's steady response to the harmonics
    ``amp`` at ``w`` (rad/s), output ``k``: at ``substeps`` instants ``tau`` spread over
    the period, the output ``C (Phi(tau) x_k + Gamma(tau) u_k)`` of the mechanics between
    samples (``u_k`` the drive held from t_k) is a linear function of the sampled loop's
    state and input, whose response to a harmonic is ``H_tau(z)``; the mean square is
    the mean over ``tau`` of ``sum |H_tau|^2 a^2 / 2``."""
    sys = servo.sampled_systems(model)["closed_loop"]
    A, B = np.asarray(sys.A), np.asarray(sys.B)[:, 1]
    mech = servo.mechanics(model)
    Ts, d = mech.sample_period, mech.delay
    nm, ns = mech.A.shape[0], A.shape[0]
    _, _, Cc, Dc = servo.controller_matrices(mech, Ts)
    applied = np.zeros(ns)  # the drive held over the period, on the loop's state
    if d == 0:
        applied[nm:nm + 2] = Cc
        applied[:nm] += Dc[0] * mech.S[0] + Dc[1] * mech.S[1]
        feed = Dc[3]  # and on the dither read at t_k
    else:
        applied[nm + 2 + d - 1] = 1.0
        feed = 0.0
    n = A.shape[0]
    z = np.exp(1j * w * Ts)
    X = np.linalg.solve(z[:, None, None] * np.eye(n)[None] - A[None],
                        np.broadcast_to(B.reshape(n, 1), (len(z), n, 1)))[:, :, 0]
    ms = 0.0
    for j in range(substeps):
        Phi, Gam = servo.zoh(mech.A, mech.B[:, 1], j * Ts / substeps)
        row = mech.C[k] @ Phi
        Ct = np.zeros(ns)
        Ct[:nm] = row
        Ct += (mech.C[k] @ Gam[:, 0]) * applied
        H = X @ Ct + (mech.C[k] @ Gam[:, 0]) * feed
        ms += 0.5 * np.sum((np.abs(H) * amp) ** 2)
    return float(math.sqrt(ms / substeps))


def _stats(y, mask):
    part = np.asarray(y)[mask]
    if part.size == 0:
        return None, None
    return float(np.sqrt(np.mean(part**2))), float(np.abs(part).max())


def _linear_response(model, inputs, *, duration, dt, x0, output):
    """The response of ``model``'s continuous friction-free loop to ``inputs`` (the
    compiled linear loop of the simulator at the step ``dt``)."""
    from toolkit.simulation import kernel as K
    from toolkit.simulation.discrete import discretize, n_steps_for
    from toolkit.simulation.inputs import input_program

    dplant = discretize(model.plant, dt)
    n = n_steps_for(duration, dt)
    prog = input_program(dplant, inputs, n)
    MT, NT, *_ = dplant.kernel_arrays
    Y = np.empty((len(dplant.output_labels), n))
    K.run_linear(MT, NT, prog.kinds, prog.par, prog.U, prog.G, dt, n, np.asarray(x0, float), Y)
    return Y[dplant.output_labels.index(output)]


@keywords
def error_budget(model, *, rate: float, dither=None, duration: float = 40.0,
                 dt: float | None = None, window: tuple = (35.0, 40.0), seed: int = 0,
                 start: str = "rest", output: str = "cross_elevation_error") -> ErrorBudget:
    """The simulated error budget of tracking at ``rate`` (module docstring).

    Parameters
    ----------
    model : toolkit.models.telescope.TelescopeModel
        The axis, with its servo and its sources.
    rate : float
        Azimuth rate command, rad/s.
    dither : toolkit.friction.dither.Dither, optional
        The dither (None: none).
    duration : float
        Length of each run, s.
    dt : float, optional
        The step, s (default: that of :func:`toolkit.models.servo_track.servo_step`).
    window : (t_start, t_end)
        The statistics window, s.
    seed : int
        Seed of the noise and the wind (every run shares it).
    start : {"rest", "steady"}
        As for :meth:`toolkit.models.telescope.TelescopeModel.track`.
    output : str
        The output whose error is split.

    Returns
    -------
    ErrorBudget
    """
    from toolkit.models.schema import OUTPUTS

    check.choice("output", output, OUTPUTS)
    check.choice("start", start, ("rest", "steady"))
    rate = check.real_scalar("rate", rate)
    t0, t1 = (check.real_scalar("window", w) for w in window)
    inputs = {"rate": rate} if dither is None else {"rate": rate, "dither": dither}
    dt, _ = servo_track.servo_step(model, inputs=inputs, dt=dt)
    v = {k: p.value for k, p in model.all_params.items()}
    has = {"quantisation": v["encoder_resolution"] > 0, "sensor_noise":
           v["rate_noise_density"] > 0, "wind": v["wind_torque_rms"] > 0}
    x0 = model.steady_state(rate) if start == "steady" else np.zeros(model.plant_matrices.n)
    run_kw = {"inputs": inputs, "duration": duration, "dt": dt, "x0": x0,
              "steady": start == "steady", "seed": seed}
    # the runs, each adding one source: the ideal servo first
    stages = [model.with_values(encoder_resolution=0.0, rate_noise_density=0.0,
                                wind_torque_rms=0.0)]
    keys = ("encoder_resolution", "rate_noise_density", "wind_torque_rms")
    for j, src in enumerate(("quantisation", "sensor_noise", "wind")):
        if has[src]:
            stages.append(stages[-1].with_values(**{keys[j]: v[keys[j]]}))
    continuous = model.controller == "continuous"
    # the servo's runs are needed for a sampled controller (its ideal run) or a source's
    # part; a continuous loop without sources has its ideal run below and nothing more
    full = ([servo_track.track_servo(m, rate, **run_kw) for m in stages]
            if not continuous or len(stages) > 1 else [])
    runs = [r[output] for r in full]
    if continuous:  # the ideal continuous loop: the simulator's exact closed loop
        base = model.with_values(encoder_resolution=0.0, rate_noise_density=0.0,
                                 wind_torque_rms=0.0)
        first = base.track(rate, dither=dither, duration=duration, dt=dt, x0=x0)
    else:
        first = full[0]
    ideal = first[output]
    t = np.arange(ideal.size) * dt
    mask = (t >= t0) & (t < t1)
    if dither is None:
        leak = np.zeros_like(ideal)
    elif continuous:
        leak = _linear_response(model, {"dither": dither}, duration=duration, dt=dt,
                                x0=np.zeros(model.plant_matrices.n), output=output)
    else:
        leak = servo_track.track_servo(stages[0], 0.0, **{**run_kw, "inputs": {"rate": 0.0,
                                                                          "dither": dither},
                                                     "x0": np.zeros(model.plant_matrices.n),
                                                     "steady": False},
                                 friction_free=True)[output]
    pred = servo_predict.predicted_rms(model, dt=dt)
    parts = {"friction": BudgetPart(
        source="friction", included=True, **dict(zip(("rms_simulated", "max_simulated"),
                                                     _stats(ideal - leak, mask), strict=True)),
        rms_predicted=None, note="the run with friction minus the dither's linear response")}
    parts["dither"] = BudgetPart(
        source="dither", included=dither is not None,
        **dict(zip(("rms_simulated", "max_simulated"), _stats(leak, mask), strict=True)),
        rms_predicted=None if dither is None else dither_rms(
            model, dither, output=output, substeps=servo_track.servo_step(
                model, inputs=inputs, dt=dt)[1] if not continuous else 1),
        note="the dither's response through the friction-free loop")
    notes = {}
    if has["quantisation"]:
        q, notes["quantisation"] = _quantisation(model, first, mask, rate=rate,
                                                 dither=dither, dt=dt)
        if q is not None:
            pred["quantisation"] = q
    k = 1
    for src in ("quantisation", "sensor_noise", "wind"):
        if has[src]:
            stat = _stats(runs[k] - runs[k - 1], mask)
            k += 1
        else:
            stat = (0.0, 0.0)
        note = f"the run with the {src.replace('_', ' ')} minus the run without"
        parts[src] = BudgetPart(
            source=src, included=has[src], rms_simulated=stat[0], max_simulated=stat[1],
            rms_predicted=pred.get(src, {}).get(output, 0.0 if not has[src] else None),
            note=note + (f"; predicted: {notes[src]}" if src in notes else ""))
    total = ideal + (runs[-1] - runs[0]) if runs else ideal
    rms, mx = _stats(total, mask)
    return ErrorBudget(output=output, window=(t0, t1), parts=parts, total_rms=rms,
                       total_max=mx)


def _quantisation(model, run, mask, *, rate, dither, dt):
    """The white model's prediction of the quantisation where the budget makes one (None
    elsewhere) and the verdict's note: the run without the rounding sticks and slips
    when more than :data:`STICK_SLIP_FRACTION` of its window is stuck."""
    stuck = np.asarray(run.stuck, dtype=bool)[mask]
    ok, note = servo_predict.quantisation_verdict(
        model, rate=rate, dither=dither, dt=dt,
        stick_slip=bool(stuck.size and stuck.mean() > STICK_SLIP_FRACTION))
    return (servo_predict.quantisation_rms(model, rate=rate, dt=dt) if ok else None), note


@keywords
def predicted_budget(model, design, *, output: str = "cross_elevation_error") -> ErrorBudget:
    """The error budget of a dither design from linear theory alone (no simulation).

    The friction's part is the design's predicted residual with the friction
    harmonics' response (:class:`toolkit.design.results.DitherDesign`: ``residual`` and
    ``harmonic_leakage``; the rms of a steady offset plus a sinusoid of that
    amplitude), the dither's the waveform's response (:func:`dither_rms`), the wind's
    and the noise's those of their spectra, the quantisation's the white model
    (:func:`toolkit.models.servo_predict.quantisation_rms`); ``rms_simulated`` and ``max_simulated``
    are None (``dither simulate`` gives them).

    Parameters
    ----------
    model : toolkit.models.telescope.TelescopeModel
        The axis.
    design : toolkit.design.results.DitherDesign
        Its design.
    output : str
        The output (``"cross_elevation_error"``).

    Returns
    -------
    ErrorBudget
    """
    pred = servo_predict.predicted_rms(model)
    v = {k: p.value for k, p in model.all_params.items()}
    has = {"quantisation": v["encoder_resolution"] > 0, "sensor_noise":
           v["rate_noise_density"] > 0, "wind": v["wind_torque_rms"] > 0}
    qnote = ""
    if has["quantisation"] and design.rate:
        from toolkit.friction.dither import Dither

        dith_q = Dither(design.amplitude, design.frequency, waveform=design.waveform) \
            if design.feasible and design.frequency else None
        # without a feasible dither the wheels stick and slip (the design's premise)
        ok, qnote = servo_predict.quantisation_verdict(model, rate=design.rate, dither=dith_q,
                                                       stick_slip=dith_q is None)
        if ok:
            pred["quantisation"] = servo_predict.quantisation_rms(model, rate=design.rate)
    fric = None
    if design.feasible and design.residual is not None:
        fric = math.sqrt(design.residual**2 + 0.5 * (design.harmonic_leakage or 0.0) ** 2)
    dith = None
    if design.feasible and design.frequency:
        from toolkit.friction.dither import Dither

        dith = dither_rms(model, Dither(design.amplitude, design.frequency,
                                        waveform=design.waveform), output=output)
    parts = {
        "friction": BudgetPart(source="friction", included=True, rms_simulated=None,
                               max_simulated=None, rms_predicted=fric,
                               note="the design's residual and friction harmonics"),
        "dither": BudgetPart(source="dither", included=bool(design.feasible),
                             rms_simulated=None, max_simulated=None, rms_predicted=dith,
                             note="the waveform through the friction-free loop")}
    for src in ("quantisation", "sensor_noise", "wind"):
        parts[src] = BudgetPart(source=src, included=has[src], rms_simulated=None,
                                max_simulated=None,
                                rms_predicted=pred.get(src, {}).get(
                                    output, None if has[src] else 0.0),
                                note=("linear prediction from its spectrum"
                                      if src in pred else "") if src != "quantisation"
                                else qnote)
    return ErrorBudget(output=output, window=None, parts=parts)
