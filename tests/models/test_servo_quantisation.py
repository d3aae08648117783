"""The linear prediction of the encoder's quantisation: the uniform white model through
the loop from the encoder reading, checked against a Monte Carlo of the same linear loop;
the budget's verdict on where it is the prediction (the input moving a count or more per
reading, the wheels sliding), against the simulated part on the built-in model and two
axes that are not it."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tests.example_axes import AXIS_34M, AXIS_70M
from toolkit.core.units import ARCSEC, DEG, MDEG
from toolkit.errors import ParameterError
from toolkit.friction.dither import Dither
from toolkit.models import servo
from toolkit.models.budget import error_budget
from toolkit.models.schema import OUTPUTS
from toolkit.models.servo_predict import (
    WHITE_FACTOR,
    loop_at,
    quantisation_motion,
    quantisation_rms,
    quantisation_verdict,
)
from toolkit.models.telescope import from_toml, gbt

RATE = 0.3 * MDEG


@pytest.fixture(scope="module")
def axes(tmp_path_factory):
    d = tmp_path_factory.mktemp("axes")
    (d / "a70.toml").write_text(AXIS_70M)
    (d / "a34.toml").write_text(AXIS_34M)
    return {"70m": lambda **kw: from_toml(d / "a70.toml", **kw),
            "34m": lambda **kw: from_toml(d / "a34.toml", **kw),
            "gbt": lambda **kw: gbt(**kw)}


@pytest.mark.slow
@pytest.mark.parametrize("axis", ["70m", "34m"])
def test_white_model_is_the_linear_loop_driven_by_uniform_rounding(axes, axis):
    """The white model's rms (the discrete Lyapunov equation) is that of the same loop
    driven by independent uniform errors of one count at each sample: a Monte Carlo of
    400 000 samples agrees to 5 % (three seeds on the 70-m axis gave 0.998-1.019; a
    window of 60 000 samples scatters by 6 %); and it scales with the resolution
    exactly."""
    res = 0.05 * ARCSEC
    model = axes[axis](controller="sampled", encoder_resolution=res)
    pred = quantisation_rms(model, rate=RATE)["cross_elevation_error"]
    assert quantisation_rms(axes[axis](controller="sampled", encoder_resolution=2 * res),
                            rate=RATE)["cross_elevation_error"] == pytest.approx(2 * pred,
                                                                              rel=1e-9)
    from scipy.signal import dlsim

    mech = servo.mechanics(model)
    A, reading, _, nm = loop_at(mech, mech.sample_period, mech.delay, None)
    C = np.zeros((1, A.shape[0]))
    C[0, :nm] = mech.C[OUTPUTS.index("cross_elevation_error")]
    n = 400_000
    e = np.random.default_rng(5).uniform(-res / 2, res / 2, n)
    _, y, _ = dlsim((A, reading[:, :1], C, np.zeros((1, 1)), mech.sample_period), e[:, None])
    sim = float(np.sqrt(np.mean(y[n // 10:, 0] ** 2)))
    assert sim == pytest.approx(pred, rel=0.05)


@pytest.mark.slow
@pytest.mark.parametrize("axis", ["gbt", "70m", "34m"])
def test_budget_predicts_quantisation_only_where_the_white_model_holds(axes, axis):
    """The budget's quantisation prediction against the part the simulation gives (the
    run with the encoder's rounding minus the run without), on the built-in model and
    two example axes, sampled, 0.01 and 0.05 arcsec, 0.3 and 3 mdeg/s, with a 40 Hz
    dither and without: where the verdict predicts it (the input moves a count or more
    per reading, the wheels slide) the white model's rms is within WHITE_FACTOR of the
    simulated part (measured 0.11-2.8 times over 48 cases: benchmarks/bench_budget.py);
    elsewhere there is no prediction, the note says why, and the white model would have
    been off by more than that factor in some of these cases (the stick-slip of the
    built-in model at 0.3 mdeg/s: 35 and 43 times)."""
    dither = Dither(0.3 * DEG, 40.0, "sine")
    seen = {True: 0, False: 0}
    worst_unpredicted = 1.0
    for res in (0.01 * ARCSEC, 0.05 * ARCSEC):
        for rate in (RATE, 10 * RATE):
            for d in (dither, None):
                model = axes[axis](controller="sampled", encoder_resolution=res)
                b = error_budget(model, rate=rate, dither=d, duration=20.0,
                                 window=(15.0, 20.0))
                q = b.parts["quantisation"]
                assert q.included and q.rms_simulated > 0
                dt = b_dt(model, d, rate)
                ok, why = quantisation_verdict(model, rate=rate, dither=d, dt=dt,
                                               stick_slip="stick and slip" in q.note)
                assert (q.rms_predicted is not None) == ok
                assert why in q.note
                white = quantisation_rms(model, rate=rate, dt=dt)["cross_elevation_error"]
                ratio = q.rms_simulated / white
                if ok:
                    assert q.rms_predicted == white
                    assert 1 / WHITE_FACTOR < ratio < WHITE_FACTOR, (res / ARCSEC, rate, d)
                    assert quantisation_motion(model, rate=rate, dither=d, dt=dt) >= 1.0
                else:
                    assert "not predicted linearly" in q.note
                    worst_unpredicted = max(worst_unpredicted, ratio, 1 / ratio)
                seen[ok] += 1
    assert seen[True] >= 2 and seen[False] >= 2
    if axis == "gbt":  # the stick-slip at 0.3 mdeg/s without dither
        assert worst_unpredicted > WHITE_FACTOR


def test_quantisation_motion_and_verdict(axes):
    """The quantiser's input motion per reading: the ramp's ``rate Ts / res`` alone
    without dither (exactly), more with one; the verdict's threshold at one count, and
    stick-slip never predicted."""
    res = 0.01 * ARCSEC
    model = axes["34m"](controller="sampled", encoder_resolution=res)
    Ts = 1.0 / model.sample_rate
    assert quantisation_motion(model, rate=RATE) == pytest.approx(RATE * Ts / res, rel=1e-12)
    d = Dither(0.3 * DEG, 40.0, "sine")
    assert quantisation_motion(model, rate=RATE, dither=d) > quantisation_motion(model,
                                                                                 rate=RATE)
    one = res / Ts
    assert quantisation_verdict(model, rate=1.01 * one)[0]
    ok, why = quantisation_verdict(model, rate=0.99 * one)
    assert not ok and "not predicted linearly" in why and "0.99 counts" in why
    ok, why = quantisation_verdict(model, rate=10 * one, stick_slip=True)
    assert not ok and "stick and slip" in why
    # a continuous controller reads at the run's step
    cont = axes["34m"](encoder_resolution=res)
    assert quantisation_motion(cont, rate=RATE, dt=1e-4) == pytest.approx(
        RATE * 1e-4 / res, rel=1e-12)
    assert quantisation_motion(axes["34m"](), rate=RATE) == math.inf


def b_dt(model, dither, rate=RATE):
    """The step the budget's runs take."""
    from toolkit.models.servo_track import servo_step

    inputs = {"rate": rate} if dither is None else {"rate": rate, "dither": dither}
    return servo_step(model, inputs=inputs, dt=None)[0]


def test_ramp_model_and_bad_input(axes):
    """The ramp model: zero rounding error at a rate that moves exactly one count per
    sample (every reading is an integer count), a sawtooth's rms at others; a bad
    method or window is refused naming it."""
    res = 0.05 * ARCSEC
    model = axes["34m"](controller="sampled", encoder_resolution=res)
    Ts = 1.0 / model.sample_rate
    exact = quantisation_rms(model, rate=res / Ts, method="ramp", window=(1.0, 5.0))
    other = quantisation_rms(model, rate=RATE, method="ramp", window=(1.0, 5.0))
    assert other["cross_elevation_error"] > 0
    # (rounding of the ramp in floating point only)
    assert exact["cross_elevation_error"] < 1e-9 * other["cross_elevation_error"]
    assert quantisation_rms(axes["34m"](), rate=RATE)["cross_elevation_error"] == 0.0
    with pytest.raises(ParameterError, match="method"):
        quantisation_rms(model, rate=RATE, method="pink")
    with pytest.raises(ParameterError, match="window"):
        quantisation_rms(model, rate=RATE, window=(5.0, 1.0))
    assert math.isfinite(other["velocity"])
