"""The linear prediction of the encoder's quantisation: the uniform white model through
the loop from the encoder reading, checked against a Monte Carlo of the same linear loop
and against the simulated part of the error budget on axes that are not the GBT model."""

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
from toolkit.models.servo_predict import loop_at, quantisation_rms
from toolkit.models.telescope import from_toml

RATE = 0.3 * MDEG


@pytest.fixture(scope="module")
def axes(tmp_path_factory):
    d = tmp_path_factory.mktemp("axes")
    (d / "a70.toml").write_text(AXIS_70M)
    (d / "a34.toml").write_text(AXIS_34M)
    return {"70m": lambda **kw: from_toml(d / "a70.toml", **kw),
            "34m": lambda **kw: from_toml(d / "a34.toml", **kw)}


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
@pytest.mark.parametrize("axis", ["70m", "34m"])
@pytest.mark.parametrize("controller", ["sampled", "continuous"])
def test_white_model_against_the_simulated_part(axes, axis, controller):
    """The budget's quantisation prediction (the white model) against the part the
    simulation gives (the dithered run with the encoder's rounding minus the run
    without): on the safe side in every case, by 2 to 28 times as measured (tracking
    at 0.3 mdeg/s the rounding errors are close to a sawtooth the loop filters, not
    white), and within a factor 40."""
    dither = Dither(0.3 * DEG, 40.0, "sine")
    for res in (0.01 * ARCSEC, 0.05 * ARCSEC):
        model = axes[axis](controller=controller, encoder_resolution=res)
        b = error_budget(model, rate=RATE, dither=dither, duration=20.0, window=(15.0, 20.0))
        q = b.parts["quantisation"]
        assert q.included and q.rms_simulated > 0
        assert q.rms_predicted == quantisation_rms(
            model, rate=RATE, dt=b_dt(model, dither))["cross_elevation_error"]
        assert q.rms_simulated < q.rms_predicted < 40 * q.rms_simulated, res / ARCSEC


def b_dt(model, dither):
    """The step the budget's runs take."""
    from toolkit.models.servo_track import servo_step

    return servo_step(model, inputs={"rate": RATE, "dither": dither}, dt=None)[0]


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
