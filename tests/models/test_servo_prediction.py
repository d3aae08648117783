"""The linear prediction of the wind's and the rate noise's error through the closed
loop against long simulated runs of the friction law."""

from __future__ import annotations

import numpy as np
import pytest

from tests.example_axes import AXIS_34M, AXIS_70M
from toolkit.core.units import DEG, MDEG
from toolkit.models import servo
from toolkit.models.telescope import from_toml, gbt

RATE = 0.3 * MDEG
DT = 1e-3
#: a long run: 1000 s, 500 correlation times of the 0.5 Hz wind; the first 20 s (the
#: start from steady sliding settling) left out
DURATION, SKIP = 1000.0, 20_000


@pytest.fixture(scope="module")
def axes(tmp_path_factory):
    d = tmp_path_factory.mktemp("axes")
    (d / "a70.toml").write_text(AXIS_70M)
    (d / "a34.toml").write_text(AXIS_34M)
    return {"gbt": gbt, "70m": lambda **kw: from_toml(d / "a70.toml", **kw),
            "34m": lambda **kw: from_toml(d / "a34.toml", **kw)}


def _part_rms(make, rate, source: dict, controller: str, output: str) -> tuple[float, bool]:
    """The rms of what ``source`` adds to ``output`` over a long run (the run with it
    minus the same run without it), and whether the wheels slid throughout."""
    kw = {"duration": DURATION, "dt": DT, "start": "steady"}
    run = make(controller=controller, **source).track(rate, seed=11, **kw)
    base = make(controller=controller).track(rate, **kw)
    part = run[output][SKIP:] - base[output][SKIP:]
    return float(np.sqrt(np.mean(part**2))), not bool(run.stuck.any())


# the GBT-like axis stick-slips at 0.3 mdeg/s: its wind part is predicted while it
# slides, at 3 mdeg/s
@pytest.mark.slow
@pytest.mark.parametrize("axis,rate,controller,wind", [
    ("34m", RATE, "continuous", 300.0),
    ("34m", RATE, "sampled", 300.0),
    ("70m", 3 * RATE, "sampled", 1e4),
    ("gbt", 10 * RATE, "sampled", 2e4),
])
def test_wind_rms_within_ten_percent_of_prediction(axes, axis, rate, controller, wind):
    """A long run's rms pointing error from the wind is within 10 % of its linear
    prediction from the wind's spectrum through the closed loop (the estimate of an
    rms over 500 correlation times scatters by a few per cent)."""
    source = {"wind_torque_rms": wind, "wind_corner_frequency": 0.5}
    pred = servo.predicted_rms(axes[axis](controller=controller, **source), dt=DT)["wind"]
    for output in ("cross_elevation_error", "encoder_error"):
        rms, slid = _part_rms(axes[axis], rate, source, controller, output)
        assert slid  # the prediction is for a sliding axis
        assert rms == pytest.approx(pred[output], rel=0.10)


@pytest.mark.slow
@pytest.mark.parametrize("axis,controller", [("34m", "sampled"), ("34m", "continuous"),
                                             ("70m", "sampled")])
def test_rate_noise_rms_within_ten_percent_of_prediction(axes, axis, controller):
    source = {"rate_noise_density": 0.05 * DEG, "rate_noise_bandwidth": 50.0}
    make = axes[axis]
    pred = servo.predicted_rms(make(controller=controller, **source), dt=DT)
    for output in ("cross_elevation_error", "velocity"):
        rms, _ = _part_rms(make, 3 * RATE, source, controller, output)
        assert rms == pytest.approx(pred["sensor_noise"][output], rel=0.10)


def test_prediction_scales_with_the_source(axes):
    """The prediction is linear: twice the wind rms, twice the error; sources a model
    does not have are not predicted."""
    make = axes["70m"]
    one = servo.predicted_rms(make(wind_torque_rms=1e3), dt=DT)
    two = servo.predicted_rms(make(wind_torque_rms=2e3), dt=DT)
    assert set(one) == {"wind"}
    for k, v in one["wind"].items():
        assert two["wind"][k] == pytest.approx(2 * v, rel=1e-9)
    assert servo.predicted_rms(make(), dt=DT) == {}
