"""The linear analyses on the sampled loop: its responses from the friction and the
dither (hold, delay, z = exp(j w Ts)), the describing function's cycle, the averaged
loop and the design's sampling constraint; each against the sampled simulator and, at a
very high sample rate, against the continuous loop. With ``controller = "continuous"``
none of them changes."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tests.example_axes import AXIS_34M, AXIS_70M
from toolkit.analysis.limitcycle import predict_limit_cycle
from toolkit.core.units import MDEG
from toolkit.design import held
from toolkit.design.selection import select_dither
from toolkit.friction.dither import Dither
from toolkit.linear.averaged import as_loop, averaged_system
from toolkit.linear.freqresp import frequency_response
from toolkit.models import servo, servo_response
from toolkit.models.telescope import from_toml

#: an invented 45-m class axis (none of the example files): heavier than the 34-m,
#: lighter than the 70-m, a 500 Hz servo
AXIS_45M = """name = "45-m azimuth"
base = "gbt"
[parameters]
moving_mass = "1.2e6 kg"
track_radius = "12 m"
gear_stiffness = "5e4 kN m/rad"
sample_rate = "500 Hz"
"""

#: the tracking rate at which each axis's describing function has a cycle
DF_RATE = {"70m": 0.02 * MDEG, "34m": 0.005 * MDEG, "45m": 0.02 * MDEG}
#: the rate at which the simulator's Coulomb-only cycle of each axis settles (the 45-m
#: axis slides at 0.02 mdeg/s without stiction)
SIM_RATE = {"70m": 0.02 * MDEG, "45m": 0.002 * MDEG}


@pytest.fixture(scope="module")
def axes(tmp_path_factory):
    d = tmp_path_factory.mktemp("axes")
    out = {}
    for name, text in (("70m", AXIS_70M), ("34m", AXIS_34M), ("45m", AXIS_45M)):
        (d / f"{name}.toml").write_text(text)
        out[name] = (lambda p: (lambda **kw: from_toml(p, **kw)))(d / f"{name}.toml")
    return out


def _continuous(model, w, inputs=("friction", "dither")):
    P = model.plant
    ii = [list(P.input_labels).index(x) for x in inputs]
    return frequency_response(P.A, np.asarray(P.B)[:, ii], P.C, w)


def _fundamental(t, y, f0):
    """The phasor ``Y`` of ``y = Im(Y exp(j 2 pi f0 t))`` and a slow polynomial (the
    start's remainder), by least squares; and the rms of what is left."""
    s = t - t.mean()
    X = np.column_stack([np.sin(2 * np.pi * f0 * t), np.cos(2 * np.pi * f0 * t)]
                        + [s ** k for k in range(6)])
    c = np.linalg.lstsq(X, y, rcond=None)[0]
    return complex(c[0], c[1]), float(np.std(y - X @ c))


@pytest.mark.parametrize("axis", ["70m", "34m"])
def test_hybrid_response_converges_to_continuous(axes, axis):
    """Without delay, the sampled loop's responses from the friction and the dither
    approach the continuous plant's as the sample rate grows, about tenfold per decade
    (the hold's lag and the sampled PI's error are first order in Ts)."""
    w = 2 * np.pi * np.array([0.05, 0.5, 2.0, 8.0, 20.0])
    ref = _continuous(axes[axis](), w)
    scale = np.abs(ref).max(axis=0, keepdims=True)
    errs = []
    for fs in (1e3, 1e4, 1e5):
        H = servo_response.hybrid_response(axes[axis](controller="sampled", sample_rate=fs), w)
        errs.append(float(np.max(np.abs(H - ref) / scale)))
    assert errs[1] < 0.15 * errs[0] and errs[2] < 0.15 * errs[1]
    assert errs[2] < 1e-3


@pytest.mark.slow
@pytest.mark.parametrize("axis", ["70m", "34m"])
def test_hybrid_dither_response_matches_the_sampled_simulator(axes, axis):
    """At 250 Hz with one sample of delay, the wheel rate's fundamental in a
    friction-free run of the sampled simulator (a sine dither read at the samples and
    held) is the hybrid response's to 3e-4 in magnitude and phase; the continuous loop's
    is off by far more (the hold's sinc and lag, the delay)."""
    fs = 250.0
    model = axes[axis](controller="sampled", sample_rate=fs, computation_delay=1 / fs)
    d0 = 1e-3
    for f0 in (13.0, 31.0, 77.0):
        run = model.track(0.0, dither=Dither(d0, f0, "sine"), duration=12.0,
                          dt=1 / (40 * fs), friction_free=True)
        keep = run.t >= 6.0
        sim, _ = _fundamental(run.t[keep], run["velocity"][keep], f0)
        w0 = [2 * np.pi * f0]
        H = servo_response.hybrid_response(model, w0, input_names=["dither"], outputs=["velocity"])
        pred = complex(H[0, 0, 0]) * d0
        assert abs(sim / pred - 1) < 3e-4, f0
        cont = complex(_continuous(axes[axis](), w0, ("dither",))[0, 0, 0]) * d0
        assert abs(cont / pred - 1) > 30 * 3e-4, f0


@pytest.mark.parametrize("axis", ["70m", "34m"])
def test_held_image_share_matches_the_sampled_simulator(axes, axis):
    """The images of the held dither (what the wheel rate holds besides its
    fundamental) in a friction-free sampled run are the predicted share: within 10 %
    near the Nyquist frequency, where they are large (0.2 and 0.6 of the wheel rate)."""
    fs = 250.0
    model = axes[axis](controller="sampled", sample_rate=fs, computation_delay=1 / fs)
    for f0 in (97.0, 120.0):
        run = model.track(0.0, dither=Dither(1e-3, f0, "sine"), duration=8.0,
                          dt=1 / (64 * fs), friction_free=True)
        keep = run.t >= 4.0
        Y, rest = _fundamental(run.t[keep], run["velocity"][keep], f0)
        sim = rest / math.hypot(rest, abs(Y) / math.sqrt(2))
        pred = float(held.image_share(model, [f0])[0])
        assert sim == pytest.approx(pred, rel=0.10), f0
    assert held.image_share(model, [20.0])[0] < 0.1 * held.image_share(model, [97.0])[0]


@pytest.mark.slow
@pytest.mark.parametrize("axis", ["70m", "34m", "45m"])
def test_sampled_describing_function_converges_to_continuous(axes, axis):
    """The describing function's cycle of the sampled loop (the balance on z = exp(j w
    Ts) with the hold) approaches the continuous loop's as the sample rate grows: its
    frequency and amplitude about tenfold closer per decade, within 1e-4 at 100 kHz."""
    rate = DF_RATE[axis]
    cont = predict_limit_cycle(axes[axis](), rate=rate, method="df")
    assert cont.exists
    errs = []
    for fs in (1e3, 1e4, 1e5):
        s = predict_limit_cycle(axes[axis](controller="sampled", sample_rate=fs), rate=rate,
                                method="df")
        assert s.exists and any("sampled loop" in n for n in s.notes)
        errs.append(max(abs(s.frequency / cont.frequency - 1),
                        abs(s.amplitude / cont.amplitude - 1),
                        abs(s.peak_to_peak["cross_elevation_error"]
                            / cont.peak_to_peak["cross_elevation_error"] - 1)))
    assert errs[1] < 0.15 * errs[0] and errs[2] < 0.15 * errs[1]
    assert errs[2] < 1e-4


def _measured_cycle(run, f_guess, output="cross_elevation_error"):
    """The settled cycle's fundamental frequency (Hz) and twice its amplitude, the
    largest Fourier fit near ``f_guess`` over the run's last 60 %."""
    from scipy.optimize import minimize_scalar

    keep = run.t > 0.4 * run.t[-1]
    t, y = run.t[keep], run[output][keep]

    def mag(f):
        X = np.column_stack([np.sin(2 * np.pi * f * t), np.cos(2 * np.pi * f * t),
                             np.ones_like(t)])
        c = np.linalg.lstsq(X, y, rcond=None)[0]
        return math.hypot(c[0], c[1])

    grid = np.linspace(0.6 * f_guess, 1.4 * f_guess, 161)
    i = int(np.argmax([mag(f) for f in grid]))
    best = minimize_scalar(lambda f: -mag(f), bracket=(grid[i - 1], grid[i], grid[i + 1]))
    return float(best.x), 2 * mag(best.x)


@pytest.mark.slow
@pytest.mark.parametrize("axis", ["70m", "45m"])
def test_sampled_describing_function_against_the_sampled_simulator(axes, axis):
    """At a realistic 250 Hz with one sample of delay, on a Coulomb-only law (the one a
    describing function describes), the sampled describing function stands to the
    sampled simulator's cycle as the continuous one to the continuous simulator's:
    the ratios of the predicted to the simulated frequency and cross-elevation
    peak-to-peak agree to 2 % (the describing function's own error on these
    position-loop cycles, 1.38-1.40 x in frequency and 1.9 x in peak-to-peak measured,
    is the same for both loops), and within a factor 1.5 and 2.5 of the simulated."""
    rate, fs = SIM_RATE[axis], 250.0
    ratios = []
    for cfg in ({}, {"controller": "sampled", "sample_rate": fs,
                     "computation_delay": 1 / fs}):
        model = axes[axis](a=1.0, **cfg)
        df = predict_limit_cycle(model, rate=rate, method="df")
        assert df.exists
        run = model.track(rate, duration=12.0 / df.frequency, dt=1e-3)
        f, ptp = _measured_cycle(run, df.frequency)
        r = (df.frequency / f, df.peak_to_peak["cross_elevation_error"] / ptp)
        assert 1 / 1.5 < r[0] < 1.5 and 1 / 2.5 < r[1] < 2.5
        ratios.append(r)
    assert ratios[1][0] == pytest.approx(ratios[0][0], rel=0.02)
    assert ratios[1][1] == pytest.approx(ratios[0][1], rel=0.02)


@pytest.mark.parametrize("axis", ["70m", "45m"])
def test_averaged_loop_on_the_sampled_loop(axes, axis):
    """The averaged system of a sampled axis reads the sampled loop's responses at the
    dither frequency and gives its loop at the sampling instants: at 100 kHz both are
    the continuous one's to 1e-3, at the axis's own rate with a sample of delay the
    wheel amplitude differs (the hold's sinc and the delay at 30 Hz)."""
    dither = Dither(0.2 * math.pi / 180, 30.0, "sine")
    rate = 0.3 * MDEG

    def wheel(model):
        av = averaged_system(model, model.friction, dither, rate=rate)
        assert av.valid
        return av.wheel_amplitude, av.k

    a_c, k_c = wheel(axes[axis]())
    a_h, k_h = wheel(axes[axis](controller="sampled", sample_rate=1e5))
    assert a_h == pytest.approx(a_c, rel=1e-3) and k_h == pytest.approx(k_c, rel=1e-3)
    # the averaged loop at the sampling instants, a python-control discrete-time system:
    # its slowest pole (log z / Ts) that of the continuous averaged loop at 100 kHz
    cont = averaged_system(axes[axis](), axes[axis]().friction, dither, rate=rate)
    assert cont.discrete is None
    fast = axes[axis](controller="sampled", sample_rate=1e5)
    av = averaged_system(fast, fast.friction, dither, rate=rate)
    assert av.discrete.dt == 1e-5
    slow_d = servo.s_poles(np.linalg.eigvals(np.asarray(av.discrete.A)), 1e-5).real.max()
    slow_c = np.linalg.eigvals(cont.matrices.A).real.max()
    assert slow_d < 0 and slow_d == pytest.approx(slow_c, rel=1e-3)
    model = axes[axis](controller="sampled")
    model = axes[axis](controller="sampled", computation_delay=1 / model.sample_rate)
    a_s, _ = wheel(model)
    assert abs(a_s / a_c - 1) > 5e-3
    # the same balance through the loop's own (sampled) responses
    loop = as_loop(model)
    H = loop.freqresp([2 * math.pi * 30.0], ["dither", "friction"], ["velocity"])[0, 0]
    ref = servo_response.hybrid_response(model, [2 * math.pi * 30.0], outputs=["velocity"])[0, 0]
    assert np.array_equal(H, ref[::-1])


def test_continuous_controller_is_untouched(axes, monkeypatch):
    """With ``controller = "continuous"`` the sampled loop is never evaluated: the
    describing function, the averaged loop and the design are those of the continuous
    plant (the hybrid response made to fail changes nothing), and the design keeps the
    samples-per-period rule."""
    model = axes["70m"](sample_rate=1000.0)
    before = predict_limit_cycle(model, rate=DF_RATE["70m"], method="df")
    design = select_dither(model, rate=0.3 * MDEG)

    def fail(*a, **k):
        raise AssertionError("the sampled loop evaluated for a continuous controller")

    monkeypatch.setattr(servo_response, "hybrid_response", fail)
    monkeypatch.setattr(servo_response, "held_images", fail)
    assert as_loop(model).sampled is None
    again = predict_limit_cycle(model, rate=DF_RATE["70m"], method="df")
    assert (again.frequency, again.amplitude, again.peak_to_peak) == \
        (before.frequency, before.amplitude, before.peak_to_peak)
    bare = predict_limit_cycle(model.plant, model.friction, rate=DF_RATE["70m"], method="df")
    assert (bare.frequency, bare.amplitude) == (before.frequency, before.amplitude)
    d2 = select_dither(model, rate=0.3 * MDEG)
    assert (d2.amplitude, d2.frequency) == (design.amplitude, design.frequency)
    row = {c.name: c for c in d2.constraints}["sampling"]
    assert row.value == pytest.approx(1000.0 / d2.frequency, rel=1e-12)


@pytest.mark.parametrize("axis", ["70m", "34m"])
def test_sampled_design_takes_the_held_rule(axes, axis):
    """At the axis's own sample rate a sampled controller's design is limited by the
    held waveform's images, not by ten samples per period: on the 70-m axis at 200 Hz,
    whose structure needs >= 22.5 Hz, the continuous rule (<= 20 Hz) leaves no design
    and the held rule does; the design table names the rule, and its value is the
    image share at the chosen frequency."""
    cont = select_dither(axes[axis](), rate=0.3 * MDEG)
    model = axes[axis](controller="sampled")
    # the 34-m axis's rate loop at its own 100 Hz is unstable with a sample of delay
    # (tests/models/test_servo_settling.py: its design has no settling), stable without
    delay = {"70m": 1, "34m": 0}[axis]
    model = axes[axis](controller="sampled", computation_delay=delay / model.sample_rate)
    d = select_dither(model, rate=0.3 * MDEG)
    assert d.feasible
    row = {c.name: c for c in d.constraints}["sampling"]
    assert held.RULE["held"] in row.explanation and row.bound == held.MAX_IMAGE_SHARE
    assert row.value == pytest.approx(held.image_share(model, [d.frequency])[0], rel=1e-12)
    assert d.frequency < model.sample_rate / 2
    if axis == "70m":
        assert not cont.feasible and d.frequency > model.sample_rate / 10


def test_loop_responses_of_a_sampled_axis(axes):
    """A sampled axis's loop responses are those of the sampled loops."""
    model = axes["34m"](controller="sampled")
    f = np.array([0.1, 1.0, 10.0])
    L = model.loop_responses(f)
    ref = servo.sampled_responses(model, f)
    assert np.array_equal(L[0], ref[0]) and np.array_equal(L[1], ref[1])


def test_sampled_describing_function_draws_the_sampled_curve(axes):
    """The sampled describing function's Nyquist curve (its plot and python-control's
    describing-function response) is the sampled loop's, not the continuous one's."""
    from toolkit.analysis.describing import SampledLoop

    model = axes["70m"](controller="sampled", sample_rate=50.0, computation_delay=0.02)
    s = predict_limit_cycle(model, rate=DF_RATE["70m"], method="df")
    H, _, _ = s._df_curves()
    w = s._df["omega_sampled"]
    assert np.array_equal(H, SampledLoop(model).response(w))
    best = max((x for x in s.intersections if x["stable"]), key=lambda x: x["amplitude"])
    assert best["response"].imag == pytest.approx(0.0, abs=1e-9 * abs(best["response"]))
    nyq = s.describing_function_response().response  # python-control's Nyquist data
    c = np.asarray(nyq.contour)
    on = c.imag > 0
    ref = SampledLoop(model).response(c.imag[on])
    assert on.sum() > 100
    assert np.allclose(np.asarray(nyq.response)[on], ref, rtol=1e-6, atol=0.0)
    fig = s.plot()
    assert len(fig.axes[0].lines) >= 3
