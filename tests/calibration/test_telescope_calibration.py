"""Calibration targets of the GBT-like models on the reference simulator (paper section IV).

Every run starts at rest at t = 0 (the paper's start) and tracks at a constant azimuth
rate for 40 s at dt = 1 ms (with dither the step that resolves it, calibrate.DT_DITHER);
statistics are over 35-40 s unless said otherwise. The calibrated model is the
built-in gbt() (every target, undithered and dithered); its variant with compliant
drives, gbt_soft_drive(), keeps the undithered ones. The
tolerances are the ones the model was calibrated to (toolkit/calibration/paper.py): the paper
gives one simulated number per figure, from a model it does not publish, so a
representative model can only be asked to land within a stated band of it.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from toolkit.calibration import paper as calibrate
from toolkit.core.units import DEG, MDEG
from toolkit.models.telescope import gbt, gbt_soft_drive


@pytest.fixture(scope="module")
def ev():
    return calibrate.evaluate(gbt())


@pytest.fixture(scope="module")
def ev_quick():
    """The built-in model, without the dither sweep (only the paper's dither is run)."""
    return calibrate.evaluate(gbt(), dither_sweep=False)


# the full evaluation (fixture ev, with the dither sweep) is the slow part; ev_quick is
# quick
@pytest.mark.parametrize("which", [pytest.param("ev", marks=pytest.mark.slow), "ev_quick"])
def test_stick_slip_amplitude_at_0p3(which, request):
    e = request.getfixturevalue(which)
    # paper: 1.4 mdeg peak-to-peak cross-elevation error, within 30 %
    assert e.pp_mdeg == pytest.approx(1.4, rel=0.3)
    # paper Fig. 10: max elevation error 0.19 mdeg, within 50 %
    assert e.el_max_mdeg == pytest.approx(0.19, rel=0.5)


@pytest.mark.parametrize("which", [pytest.param("ev", marks=pytest.mark.slow), "ev_quick"])
def test_onset_between_0p3_and_0p5(which, request):
    e = request.getfixturevalue(which)
    for r in calibrate.STICK_RATES_MDEG_S:  # stick-slip: both stuck and slipping
        assert 0.0 < e.stuck_fraction[r] < 1.0, r
    for r in calibrate.SMOOTH_RATES_MDEG_S:  # smooth: never stuck after the transient
        assert e.stuck_fraction[r] == 0.0, r


@pytest.mark.slow
def test_dithered_targets(ev):
    """Paper section IV: Fig. 8's optimum in 0.12-0.27 deg/s, and with 0.18 deg/s at
    30 Hz the max errors over 35-40 s within 2 x of 0.08 (cross-elevation) and 0.014 mdeg
    (elevation)."""
    assert 0.12 <= ev.best_amplitude <= 0.27
    assert 0.04 <= ev.xel_018_mdeg <= 0.16
    assert 0.007 <= ev.el_018_mdeg <= 0.028
    a = ev.amplitudes
    # the shape of Fig. 8: too small a dither leaves stick-slip (at 0.03 deg/s above
    # half the undithered error), and above the optimum the error rises with the
    # amplitude (the leakage, toolkit.studies.mechanism): at 0.45 deg/s at least 1.5 x the optimum
    assert ev.xel_max_dither_mdeg[0] > 0.5 * ev.xel_max_mdeg
    assert ev.xel_max_dither_mdeg[-1] > 1.5 * ev.xel_max_dither_mdeg.min()
    assert a[0] == 0.03 and a[-1] == 0.45


def test_paper_dither_errors_of_the_built_in_model(ev_quick):
    """With the paper's dither (0.18 deg/s, 30 Hz) the built-in model's max errors over
    35-40 s lie within 2 x of the paper's 0.08 mdeg (cross-elevation; 0.0551 mdeg) and
    0.014 mdeg (elevation; 0.0140 mdeg), the calibration's bands."""
    assert 0.04 <= ev_quick.xel_018_mdeg <= 0.16
    assert 0.007 <= ev_quick.el_018_mdeg <= 0.028


@pytest.mark.slow
def test_compliant_drive_variant_leaks_far_less():
    """The compliant drives of gbt_soft_drive() isolate the dish: with the paper's dither
    it leaves over 20 x less than the paper's 0.08 mdeg (docs/guide/dither-error.md),
    while it keeps the undithered targets (1.4 mdeg peak-to-peak within 30 %)."""
    e = calibrate.evaluate(gbt_soft_drive(), dither_sweep=False)
    assert e.xel_018_mdeg < 0.08 / 20
    assert e.pp_mdeg == pytest.approx(1.4, rel=0.3)


@pytest.mark.slow
def test_every_target_of_the_calibrated_model(ev):
    assert ev.met, {k: v for k, v in ev.targets().items() if not v[0]}


def test_track_from_rest_and_steady():
    """track(): the natural start (rest) and the steady start reach the same smooth motion
    at 1 mdeg/s. At 0.3 mdeg/s two attractors coexist: stick-slip from rest (the paper's
    start, track()'s default) and steady sliding, which is locally stable, from the steady
    start (the linear loop is stable and sliding never returns the wheel rate to zero)."""
    m = gbt()
    rest = m.track(1.0 * MDEG)
    steady = m.track(1.0 * MDEG, start="steady")
    for res in (rest, steady):
        assert res.stuck_fraction(20.0, 40.0) == 0.0
        # settled: wheel rate at the commanded one within 1e-6 relative
        assert np.allclose(res.velocity[-1000:], m.wheel_ratio * 1.0 * MDEG, rtol=1e-6)
    slow = m.track(0.3 * MDEG, start="steady")
    assert slow.stuck_fraction() == 0.0
    assert m.track(0.3 * MDEG).stuck_fraction(20.0, 40.0) > 0.5


def test_track_dither_is_azimuth_rate():
    """The dither input is an azimuth rate: a 30 Hz dither of 0.18 deg/s reaches the wheel
    rate command multiplied by the wheel ratio (checked on the friction-free loop)."""
    m = gbt()
    P = m.plant
    iz = list(P.state_labels).index("rate_integral")
    assert P.B[iz, P.input_labels.index("dither")] == pytest.approx(m.wheel_ratio)
    assert P.B[iz, P.input_labels.index("rate")] == pytest.approx(m.wheel_ratio)
    res = m.track(0.3 * MDEG, dither=calibrate.dither(amplitude_deg_s=0.18), duration=1.0)
    assert np.isfinite(res["cross_elevation_error"]).all()
    # n_steps = floor(duration / dt) samples from t = 0
    assert res.t[-1] == pytest.approx((math.floor(1.0 / res.dt) - 1) * res.dt, rel=1e-12)
    assert res.dt < 1e-3  # the default step resolves the 30 Hz dither
    _ = DEG


def test_write_tags_calibrated(tmp_path):
    """calibrate.write stores values in a parameter file, tags them calibrated with the
    target that set them and keeps the reason; the file still loads."""
    from toolkit.models.schema import GBT_TOML
    from toolkit.models.telescope import from_toml

    path = tmp_path / "gbt.toml"
    path.write_text(GBT_TOML.read_text())
    calibrate.write({"gear_stiffness": 9e7, "mode_elevation_gain": [1.0, 2.0, 3.0, 4.0]},
                    path=path)
    m = from_toml(path)
    assert m.params["gear_stiffness"].value == 9e7
    assert m.params["gear_stiffness"].provenance == "calibrated"
    assert "gearbox" in m.params["gear_stiffness"].note  # reason kept
    assert "stage C" in m.params["gear_stiffness"].note
    assert m.params["mode_elevation_gain"].value == (1.0, 2.0, 3.0, 4.0)
    assert m.params["mu"].provenance == "published"  # others untouched
    with pytest.raises(ValueError, match="mu"):
        calibrate.write({"mu": 0.001}, path=path)  # not a calibration parameter
    from toolkit.models.schema import GBT_SOFT_DRIVE_TOML

    for built_in in (GBT_TOML, GBT_SOFT_DRIVE_TOML):  # the package's own files: never
        with pytest.raises(ValueError, match="never written"):
            calibrate.write({"gear_stiffness": 9e7}, path=built_in)


def test_pinion_torque_below_paper_bound():
    """Paper section IV (Fig. 4b): at 0.3 mdeg/s the torque at the pinion stays below
    5642 N m (50,000 lb-in). The simulated pinion torque per drive, dynamics included,
    peaks at 4088 N m over the whole run, 1 % above the stiction Ts / 16."""
    m = gbt()
    res = m.track(0.3 * MDEG)
    assert res.max_abs("pinion_torque") < 5642.0
    assert res.max_abs("pinion_torque") > m.pinion_friction[1]  # it does reach breakaway
