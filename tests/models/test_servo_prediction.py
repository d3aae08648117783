"""The linear prediction of the wind's and the rate noise's error through the closed
loop against long simulated runs of the friction law."""

from __future__ import annotations

import numpy as np
import pytest

from tests.example_axes import AXIS_34M, AXIS_70M
from toolkit.core.units import DEG, MDEG
from toolkit.models import servo_predict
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
    pred = servo_predict.predicted_rms(axes[axis](controller=controller, **source), dt=DT)["wind"]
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
    pred = servo_predict.predicted_rms(make(controller=controller, **source), dt=DT)
    for output in ("cross_elevation_error", "velocity"):
        rms, _ = _part_rms(make, 3 * RATE, source, controller, output)
        assert rms == pytest.approx(pred["sensor_noise"][output], rel=0.10)


def test_prediction_scales_with_the_source(axes):
    """The prediction is linear: twice the wind rms, twice the error; sources a model
    does not have are not predicted."""
    make = axes["70m"]
    one = servo_predict.predicted_rms(make(wind_torque_rms=1e3), dt=DT)
    two = servo_predict.predicted_rms(make(wind_torque_rms=2e3), dt=DT)
    assert set(one) == {"wind"}
    for k, v in one["wind"].items():
        assert two["wind"][k] == pytest.approx(2 * v, rel=1e-9)
    assert servo_predict.predicted_rms(make(), dt=DT) == {}


@pytest.mark.slow
@pytest.mark.parametrize("controller", ["continuous", "sampled"])
def test_davenport_gusts_within_ten_percent_of_prediction(axes, controller):
    """Davenport's gusts at 8 m/s on a 300 m^2 dish: a 3000 s run's rms pointing error
    is within 10 % of the integral of the gust torque's spectrum through the loop (the
    gusts' spectrum peaks near 150 s, so a run holds some twenty of its periods)."""
    make = axes["34m"]
    source = {"wind_spectrum": "davenport", "wind_speed": 8.0, "wind_area": 300.0,
              "wind_drag_coefficient": 1.2, "wind_arm": 1.0}
    pred = servo_predict.predicted_rms(make(controller=controller, **source), dt=DT)["wind"]
    kw = {"duration": 3000.0, "dt": DT, "start": "steady"}
    run = make(controller=controller, **source).track(RATE, seed=2, **kw)
    base = make(controller=controller).track(RATE, **kw)
    assert not run.stuck.any()
    for output in ("cross_elevation_error", "encoder_error"):
        part = (run[output] - base[output])[SKIP:]
        assert float(np.sqrt(np.mean(part**2))) == pytest.approx(pred[output], rel=0.10)


def test_davenport_spectrum_integral():
    """Davenport's spectrum integrates to the gusts' variance 6 kappa U^2."""
    from toolkit.models.disturbance import davenport_velocity_psd

    f = np.logspace(-7, 4, 400_000)
    var = np.trapezoid(davenport_velocity_psd(f, speed=12.0, kappa=0.005), f)
    assert var == pytest.approx(6 * 0.005 * 12.0**2, rel=1e-3)


@pytest.mark.parametrize("axis", ["34m", "70m"])
def test_measured_series_prediction_and_units(axes, tmp_path, axis):
    """A measured torque series in kN m (its unit in the header) enters as the wind: its
    error is predicted from its periodogram through the loop to 1 % (two sines, steady),
    and the same file in N m gives the same run."""
    t = np.arange(0.0, 130.0, 0.01)
    torque = 300 * np.sin(2 * np.pi * 0.3 * t) + 100 * np.sin(2 * np.pi * 2.1 * t)
    kn = tmp_path / "gust_kN.csv"
    np.savetxt(kn, np.column_stack([t, torque / 1e3]), delimiter=",",
               header="time [s], torque [kN m]", comments="")
    nm = tmp_path / "gust_N.csv"
    np.savetxt(nm, np.column_stack([t * 1e3, torque]), delimiter=",",
               header="time (ms), torque (N m)", comments="")
    make = axes[axis]
    model = make(controller="sampled", wind_series=str(kn))
    pred = servo_predict.predicted_rms(model, dt=DT)["wind"]["cross_elevation_error"]
    kw = {"duration": 120.0, "dt": DT, "start": "steady"}
    run = model.track(RATE, **kw)
    base = make(controller="sampled").track(RATE, **kw)
    part = (run["cross_elevation_error"] - base["cross_elevation_error"])[SKIP:]
    assert float(np.sqrt(np.mean(part**2))) == pytest.approx(pred, rel=0.01)
    again = make(controller="sampled", wind_series=str(nm)).track(RATE, **kw)
    np.testing.assert_allclose(again["cross_elevation_error"], run["cross_elevation_error"],
                               rtol=0, atol=1e-12 * np.ptp(run["cross_elevation_error"]))


@pytest.mark.parametrize("text,key", [
    ("time, torque\n0, 1\n1, 2\n", "wind_series"),
    ("time [s], torque [kg]\n0, 1\n1, 2\n", "wind_series"),
    ("time [s], torque [N m]\n0, 1\n0, 2\n", "wind_series"),
])
def test_bad_series_refused_at_load(tmp_path, text, key):
    (tmp_path / "w.csv").write_text(text)
    path = tmp_path / "axis.toml"
    path.write_text(AXIS_34M + 'wind_series = "w.csv"\n')
    from toolkit.errors import ParameterError

    with pytest.raises(ParameterError) as err:
        from_toml(path)
    assert key in str(err.value)


def test_series_shorter_than_the_run_refused(axes, tmp_path):
    from toolkit.errors import ParameterError

    (tmp_path / "w.csv").write_text("time [s], torque [N m]\n0, 1\n5, 2\n")
    path = tmp_path / "axis.toml"
    path.write_text(AXIS_34M + 'wind_series = "w.csv"\n')
    model = from_toml(path)
    with pytest.raises(ParameterError, match="wind_series"):
        model.track(RATE, duration=10.0, dt=DT)
    assert model.track(RATE, duration=4.0, dt=DT)["encoder_error"].size == 4000


def test_davenport_needs_its_geometry(axes):
    from toolkit.errors import ParameterError

    with pytest.raises(ParameterError, match="wind_area"):
        axes["34m"](wind_spectrum="davenport", wind_speed=10.0)
