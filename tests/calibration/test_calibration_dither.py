"""Dithered targets of the general calibration (toolkit.calibration.fitting): window quantities
of runs with a dither, and the simulated Fig. 8 optimum ``best_dither_amplitude``, on a
70-m class axis that is not the GBT."""

from __future__ import annotations

import pytest

from tests.example_axes import AXIS_70M
from toolkit.calibration import fitting as cal
from toolkit.core.units import DEG, MDEG
from toolkit.models.telescope import from_toml
from toolkit.studies import mechanism as mech

#: the paper's protocol (40 s from rest, window 35-40 s): the 70-m axis slides steadily
#: at 0.3 mdeg/s, and by then its dithered window error is the steady 30 Hz leakage (in
#: a 10 s run the remainder of the start still dominates)
SHORT = cal.Settings(dither_amplitudes=(0.09 * DEG, 0.18 * DEG, 0.36 * DEG))


@pytest.fixture(scope="module")
def axis(tmp_path_factory):
    path = tmp_path_factory.mktemp("axis") / "my.toml"
    path.write_text(AXIS_70M)
    return from_toml(path)


def test_dithered_window_quantities_are_the_leakage(axis):
    """With a dither named, the window maxima come from the dithered run: on this axis,
    which slides without sticking, they are the linear leakage |H_d->y| d0 within 10 %
    (the friction's harmonics and the remainder of the start are below 1 % of it), and
    the run without dither, named in the same call, is ten times smaller."""
    d0, f0 = 0.18 * DEG, 30.0
    tx = cal.Target("cross_elevation_max", value=1.0, rate=0.3 * MDEG,
                    dither_amplitude=d0, dither_frequency=f0)
    te = cal.Target("elevation_max", value=1.0, rate=0.3 * MDEG,
                    dither_amplitude=d0, dither_frequency=f0)
    t0 = cal.Target("cross_elevation_max", value=1.0, rate=0.3 * MDEG)
    x, e, x0 = cal.measure(axis, targets=[tx, te, t0], settings=SHORT)
    g = mech.leakage_gain(axis, frequency=f0)
    assert x == pytest.approx(g["cross_elevation_error"] * d0, rel=0.10)
    assert e == pytest.approx(g["elevation_error"] * d0, rel=0.10)
    assert x0 < 0.1 * x
    assert "30 Hz, 0.18 deg/s dither" in tx.describe()


def test_best_dither_amplitude_is_the_smallest_on_a_leakage_line(axis):
    """Where the error is the leakage alone (no sticking to remove), it grows with the
    amplitude, so the sweep's optimum is its smallest amplitude."""
    t = cal.Target("best_dither_amplitude", value=0.18 * DEG, rate=0.3 * MDEG,
                   dither_frequency=30.0)
    assert cal.measure(axis, targets=[t], settings=SHORT)[0] == pytest.approx(0.09 * DEG, rel=1e-12)
    with pytest.raises(ValueError, match="dither_amplitudes"):
        cal.measure(axis, targets=[t], settings=cal.Settings())


@pytest.mark.slow
def test_fit_to_a_dithered_elevation_target(axis):
    """The dithered elevation error is linear in the elevation gains: a target of twice
    the model's value is reached with a factor 2 on them (to the search's 0.1 % in log,
    2e-3 allowed), through the general fit's dithered runs."""
    kw = dict(rate=0.3 * MDEG, dither_amplitude=0.18 * DEG, dither_frequency=30.0)
    e0 = cal.measure(axis, targets=[cal.Target("elevation_max", value=1.0, **kw)],
                     settings=SHORT)[0]
    target = cal.Target("elevation_max", value=2 * e0, tolerance=0.01, **kw)
    res = cal.fit(axis, free=[cal.FreeParameter("mode_elevation_gain", bounds=(0.5, 4.0))],
                  targets=[target], settings=SHORT)
    g0 = axis.params["mode_elevation_gain"].value
    assert [a / b for a, b in zip(res.values["mode_elevation_gain"], g0, strict=True)] == \
        pytest.approx([2.0] * len(g0), rel=2e-3)


@pytest.mark.parametrize("kw, match", [
    (dict(quantity="breakaway_torque", value=1.0, dither_frequency=30.0), "takes no dither"),
    (dict(quantity="cross_elevation_max", value=1.0, rate=1e-5, dither_amplitude=0.003),
     "both"),
    (dict(quantity="best_dither_amplitude", value=0.003, rate=1e-5), "dither_frequency"),
    (dict(quantity="best_dither_amplitude", value=0.003, rate=1e-5, dither_frequency=30.0,
          dither_amplitude=0.003), "sweeps"),
    (dict(quantity="elevation_max", value=1.0, rate=1e-5, dither_amplitude=-1.0,
          dither_frequency=30.0), "dither_amplitude"),
])
def test_dithered_target_errors(kw, match):
    with pytest.raises(ValueError, match=match):
        cal.Target(**kw)


def test_targets_file_with_dither(tmp_path):
    """A targets file names the dither with units; the settings take the sweep."""
    path = tmp_path / "t.toml"
    path.write_text("""
[parameters.gear_stiffness]
bounds = ["1e4 kN m/rad", "1e6 kN m/rad"]
[[target]]
quantity = "cross_elevation_max"
rate = "0.3 mdeg/s"
value = "0.08 mdeg"
dither_amplitude = "0.18 deg/s"
dither_frequency = "30 Hz"
[[target]]
quantity = "best_dither_amplitude"
rate = "0.3 mdeg/s"
value = "0.18 deg/s"
dither_frequency = "30 Hz"
[settings]
dither_ramp = "2 s"
dither_amplitudes = ["0.12 deg/s", "0.18 deg/s", "0.24 deg/s"]
""")
    free, targets, settings, _ = cal.read_targets(path)
    assert targets[0].dither_amplitude == pytest.approx(0.18 * DEG)
    assert targets[0].dither_frequency == 30.0
    assert targets[1].value == pytest.approx(0.18 * DEG)
    assert settings.dither_amplitudes == pytest.approx((0.12 * DEG, 0.18 * DEG, 0.24 * DEG))
    assert settings.dither_ramp == 2.0
    path.write_text(path.read_text().replace('"0.18 deg/s"\ndither_frequency',
                                             '"0.18 mdeg"\ndither_frequency'))
    with pytest.raises(ValueError, match="dither_amplitude"):
        cal.read_targets(path)
