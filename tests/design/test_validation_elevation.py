"""The validation of an elevation axis's design judges its elevation error (the error
the design minimised), reports its cross-elevation error beside it as the
cross-coupling, and draws and prints it so; the built-in elevation example and an
invented 64-m elevation axis (on its base, lighter, four pinions, its own modes)."""

from __future__ import annotations

import numpy as np
import pytest

from toolkit.core.units import ARCSEC, MDEG
from toolkit.design.selection import select_dither
from toolkit.design.validation import validate
from toolkit.models.elevation import elevation100, from_toml

RATE = 0.03 * MDEG

#: an elevation axis of a 64-m class dish (assumed values; not a real telescope's)
AXIS_64M_EL = """name = "64-m elevation"
kind = "elevation"
base = "elevation100"
[parameters]
elevating_mass = "1.6e6 kg"
elevation_inertia = { value = "9e8 kg m^2", provenance = "assumed", reason = "scaled" }
pinions = 4
elevation = "50 deg"
mode_frequency = ["2.2 Hz", "4.8 Hz"]
mode_damping = [0.02, 0.02]
mode_participation = [0.4, 0.15]
mode_encoder_gain = [0.08, 0.03]
mode_elevation_gain = [1.4, -0.6]
mode_cross_elevation_gain = [0.2, 0.08]
"""


@pytest.fixture(scope="module", params=["elevation100", "64-m"])
def model(request, tmp_path_factory):
    if request.param == "elevation100":
        return elevation100()
    path = tmp_path_factory.mktemp("el") / "el64.toml"
    path.write_text(AXIS_64M_EL)
    return from_toml(path)


# a coarse step on purpose: what the test checks does not need the dither resolved
@pytest.mark.filterwarnings("ignore::toolkit.simulation.steps.StepWarning")
def test_the_validation_of_an_elevation_axis_judges_its_elevation_error(model):
    d = select_dither(model, rate=RATE)
    assert d.feasible and d.error_output == "elevation_error"
    v = validate(d, model, amplitudes=[0.5 * d.amplitude, 2 * d.amplitude], duration=8.0,
                 window=(6.0, 8.0), ramp=1.0, dt=1e-3, refine=2)
    assert v.error_output == "elevation_error" and v.judged == "elevation"
    # the sweep, its minimum and both ratios are the elevation error's
    judged = np.concatenate([v.simulated_elevation_error, v.refined_cross_elevation_error])
    assert v.sweep_minimum == judged.min()
    assert not np.array_equal(v.simulated_elevation_error, v.simulated_cross_elevation_error)
    assert v.chosen_simulated_error == v.chosen_simulated_elevation_error
    assert v.ratio_to_sweep_minimum == v.chosen_simulated_elevation_error / v.sweep_minimum
    assert v.prediction_ratio == pytest.approx(
        v.chosen_predicted_elevation_error / v.chosen_simulated_elevation_error, rel=1e-15)
    assert v.predicted_error.shape == v.amplitudes.shape
    assert v.chosen_predicted_error == v.chosen_predicted_elevation_error
    # it prints and draws the elevation error, the cross-elevation error beside it
    text = repr(v)
    assert "simulated max |elevation|" in text and "simulated max |cross-el|" in text
    assert "sweep minimum (elevation)" in v.table()
    fig = v.plot(error_unit="arcsec")
    (ax,) = fig.axes
    assert ax.get_ylabel() == "max |elevation error| [arcsec]"
    np.testing.assert_allclose(ax.lines[0].get_ydata(), v.simulated_elevation_error / ARCSEC)
    assert "elevation error over" in fig.texts[0].get_text() or \
        "elevation error over" in (fig._suptitle.get_text() if fig._suptitle else "")
    # the robust study and the law check judge the same error
    from toolkit.design.law_validation import check_laws

    lc = check_laws(d, model, duration=8.0, window=(6.0, 8.0), ramp=1.0, dt=1e-3,
                    laws={"Karnopp": model.friction})
    assert lc.error_output == "elevation_error"
    assert lc.judged_max[0] == lc.max_el[0] and lc.judged_max_off.size == 1


@pytest.mark.filterwarnings("ignore::toolkit.simulation.steps.StepWarning")
def test_the_robustness_study_of_an_elevation_axis_judges_its_elevation_error(model):
    from toolkit.studies.sweeps import robustness

    d = select_dither(model, rate=RATE)
    rob = robustness(model, design_or_dither=d, n=3, seed=2, duration=8.0, dt=1e-3,
                     window=(6.0, 8.0), progress=False, rate_range=(0.02 * MDEG, 0.04 * MDEG))
    assert rob.criteria["error"] == "elevation_error"
    tb = rob.table
    worst = int(np.argmax(tb["max_el"]))
    assert rob.worst_case["max_el"] == tb["max_el"][worst] == rob.worst_max_el
    assert rob.worst_max_xel == tb["max_xel"][worst]
    # a case is quenched only if its elevation error's peak-to-peak fell enough
    for i in range(rob.n):
        if tb["quenched"][i]:
            assert tb["pp_el"][i] <= rob.criteria["max_pp_ratio"] * tb["pp_el_off"][i]
