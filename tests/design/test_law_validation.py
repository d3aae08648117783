"""Designs checked under the Stribeck and LuGre laws: validate(law=), check_laws and
select_dither(law=), on the GBT-like model and on a small two-mass plant."""

import numpy as np
import pytest

from tests.design.test_design_plants import two_mass_plant
from tests.lazy import deferred
from toolkit.core.units import MDEG
from toolkit.design.law_validation import SLIDE_MARGIN, check_laws, friction_variants
from toolkit.design.selection import select_dither
from toolkit.design.validation import validate
from toolkit.friction.karnopp import Karnopp
from toolkit.friction.laws import LuGre, lugre_gbt_like
from toolkit.simulation.simulator import simulate

# law_analysis subclasses python-control's nonlinearity: imported on a test's first call
lugre_sliding_amplitude = deferred("toolkit.friction.law_analysis", "lugre_sliding_amplitude")

RATE = 0.3 * MDEG
#: the two-mass plant's law (azimuth coordinate, as in tests/design/test_validation.py)
KARNOPP = Karnopp(1e8, 1.25e8, 0.67 * MDEG / 50)


def plant_lugre(z=2e-7):
    """LuGre variant of KARNOPP for the two-mass plant: steady deflection z rad."""
    return LuGre(sigma0=KARNOPP.Tc / z, sigma1=0.0, sigma2=0.0, Tc=KARNOPP.Tc,
                 Ts=KARNOPP.Ts, vs=1e-4, vc=KARNOPP.vc)


@pytest.fixture(scope="module")
def plant_design():
    p = two_mass_plant()
    return p, select_dither(p, KARNOPP, rate=RATE, sample_rate=1000.0, check_need=False)


@pytest.mark.slow
def test_validate_with_a_law_runs_that_law(plant_design):
    """The chosen point of validate(law=) is the simulator's run of that law (same
    protocol), on a plant that is not the GBT model."""
    p, d = plant_design
    law = plant_lugre()
    v = validate(d, p, friction=KARNOPP, amplitudes=[d.amplitude], duration=4.0,
                 window=(3.0, 4.0), ramp=1.0, law=law)
    assert v.law is law
    r = simulate(p, law, 4.0, dt=v.dt, inputs={"rate": RATE, "dither": d.dither(ramp=1.0)})
    assert v.chosen_simulated_cross_elevation_error == pytest.approx(
        r.max_abs("cross_elevation_error", 3.0, 4.0), rel=1e-12)
    base = validate(d, p, friction=KARNOPP, amplitudes=[d.amplitude], duration=4.0,
                    window=(3.0, 4.0), ramp=1.0)
    assert base.law is None
    assert base.chosen_predicted_cross_elevation_error == v.chosen_predicted_cross_elevation_error


def test_select_dither_slides_the_lugre_contact_on_a_small_plant(plant_design):
    """Without the presliding prediction (``lugre_presliding=False``) a LuGre design
    must slide the contact by SLIDE_MARGIN."""
    p, d = plant_design
    # a contact compliant enough that the paper-law design's wheel amplitude is half of
    # what sliding it needs: SLIDE_MARGIN 2 pi f Ts z / Tc = 2 wheel_amplitude
    z = 2 * d.wheel_amplitude * KARNOPP.Tc / (SLIDE_MARGIN * 2 * np.pi * d.frequency
                                              * KARNOPP.Ts)
    law = plant_lugre(z=z)
    need = SLIDE_MARGIN * lugre_sliding_amplitude(law, d.frequency)
    assert d.wheel_amplitude < need  # the paper-law design would only deflect it
    d2 = select_dither(p, KARNOPP, rate=RATE, sample_rate=1000.0, check_need=False,
                       law=law, lugre_presliding=False)
    assert d2.feasible, d2.reason
    con = {c.name: c for c in d2.constraints}["lugre_sliding"]
    assert con.satisfied and d2.wheel_amplitude >= SLIDE_MARGIN * lugre_sliding_amplitude(
        law, d2.frequency) * (1 - 1e-9)
    assert d2.amplitude > d.amplitude and "slides the LuGre contact" in d2.reason
    # a stiff contact changes nothing but the recorded check (with the Karnopp design's
    # quench rule: a LuGre law's default is the breakaway rule)
    d3 = select_dither(p, KARNOPP, rate=RATE, sample_rate=1000.0, check_need=False,
                       law=plant_lugre(z=1e-9), lugre_presliding=False,
                       quench_rule=d.settings.quench_rule)
    assert d3.amplitude == d.amplitude and d3.constraints[-1].name == "lugre_sliding"


@pytest.mark.slow
def test_gbt_design_under_every_law(model, design):
    """The figures of docs/guide/friction-laws.md (40 s runs, window 35-40 s)."""
    res = check_laws(design, model)
    by = dict(zip(res.names, range(len(res.names)), strict=True))
    k = by["Karnopp"]
    assert res.cycling[k] and res.quenched[k]
    assert 0.5 <= res.prediction_ratio[k] <= 2.0
    s = by["Stribeck vs=0.1 mm/s"]
    assert res.cycling[s] and res.quenched[s]
    # a Stribeck speed far above the slip rates: the friction hardly drops at breakaway
    assert not res.cycling[by["Stribeck vs=10 mm/s"]]
    j1 = by["LuGre z=1 um"]  # the dither slides this contact (measured 4.3 x its
    assert res.wheel_amplitude > SLIDE_MARGIN * res.sliding_amplitude[j1]  # sliding
    assert 0.5 <= res.prediction_ratio[j1] <= 2.0  # amplitude; prediction 0.514 x)
    # at 94 Hz the design moves the 5 um contact below (0.86 x) and the 20 um one well
    # below (0.21 x) its sliding amplitude: the contact deflects and the error grows
    # (measured 2.06, 22.5 and 29.4 udeg for 1, 5 and 20 um)
    for nm in ("LuGre z=5 um", "LuGre z=20 um"):
        j = by[nm]
        assert res.wheel_amplitude < SLIDE_MARGIN * res.sliding_amplitude[j]
        assert res.max_xel[j] > 3 * res.max_xel[j1]
    assert "Karnopp" in res.table()


@pytest.mark.slow
def test_gbt_design_for_a_compliant_contact(model, design):
    law = lugre_gbt_like(model, microslip=2e-5)
    held = select_dither(model, rate=RATE, law=law, check_need=False)
    # the compliant contact needs more than the drives' 1 deg/s: said, with the number
    assert not held.feasible and "LuGre contact needs" in held.reason
    d2 = select_dither(model, rate=RATE, law=law, check_need=False, max_amplitude=None)
    assert d2.feasible and d2.amplitude > design.amplitude
    both = check_laws(d2, model, laws={"LuGre": law}, duration=20.0, window=(15.0, 20.0))
    old = check_laws(design, model, laws={"LuGre": law}, duration=20.0, window=(15.0, 20.0))
    # over 15-20 s of 20 s runs (the dither switched on at t = 0) the sliding contact
    # settles sooner; over 35-40 s of the paper's run the redesign (20.2 deg/s at
    # 100 Hz) leaves 11.5 against 29.4 udeg (docs/guide/friction-laws.md)
    assert both.max_xel[0] < 0.7 * old.max_xel[0]


def test_variants_keep_the_model_levels(model):
    v = friction_variants(model)
    assert v["Karnopp"] is model.friction and len(v) == 7
    assert all(law.Tc == model.friction.Tc and law.Ts == model.friction.Ts
               for law in v.values())


def test_bad_input(model, design, plant_design):
    with pytest.raises(TypeError, match=r"laws\['x'\]"):
        check_laws(design, model, laws={"x": 1.0})
    with pytest.raises(ValueError, match="at least one"):
        check_laws(design, model, laws={})
    with pytest.raises(TypeError, match="TelescopeModel"):
        check_laws(design, plant_design[0])
    with pytest.raises(TypeError, match="law must be"):
        validate(design, model, law="lugre")
    with pytest.raises(TypeError, match="law must be"):
        select_dither(model, rate=RATE, law=object(), check_need=False)
    with pytest.raises(ValueError, match="window"):
        check_laws(design, model, window=(1.0, 2.0), ramp=5.0)
