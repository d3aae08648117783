"""The LuGre contact's share of the held-wheel torque (DitherPredictor.contact_ratio) and
the design option that scales the quench and the sliding check by it (lugre_contact),
on the family's 70-m LuGre axis and a small two-mass plant (not the GBT model)."""

import math
from dataclasses import replace

import numpy as np
import pytest

from tests.design.family import build, member
from tests.design.test_design_plants import two_mass_plant
from tests.design.test_law_validation import KARNOPP, RATE, plant_lugre
from toolkit.design.predictor import DitherPredictor
from toolkit.design.selection import DesignSettings, select_dither
from toolkit.design.settings import with_options
from toolkit.errors import ParameterError
from toolkit.friction.laws import stribeck_gbt_like

FREQS = [15.0, 20.0, 30.0]


def _share(plant, law, lugre_contact=True):
    p = DitherPredictor(plant, KARNOPP, rate=RATE, settings=with_options(
        None, law=law, lugre_contact=lugre_contact))
    return p, p.contact_ratio(FREQS)


def test_share_is_one_without_a_lugre_contact():
    """No law, a Stribeck law or the option off: the held wheel takes the whole torque
    (the design's numbers are those of the Karnopp quench)."""
    plant = two_mass_plant()
    assert np.array_equal(_share(plant, None)[1], np.ones(3))
    assert np.array_equal(_share(plant, plant_lugre(), lugre_contact=False)[1], np.ones(3))
    model, _ = build("70m-200Hz-lugre")
    p = DitherPredictor(model, rate=member("70m-200Hz-lugre").rate, settings=with_options(
        None, law=stribeck_gbt_like(model), lugre_contact=True))
    assert np.array_equal(p.contact_ratio(FREQS), np.ones(3))


def test_share_tends_to_one_for_a_stiff_contact_and_to_zero_for_a_soft_one():
    """A contact far stiffer than the axis at the wheel is a held wheel (share 1); a soft
    one takes the share |Z H_fv| of the torque (it falls in proportion to sigma0)."""
    plant = two_mass_plant()
    _, stiff = _share(plant, plant_lugre(z=1e-14))
    assert np.allclose(stiff, 1.0, atol=1e-3)
    p, soft = _share(plant, plant_lugre(z=1e-3))
    _, softer = _share(plant, plant_lugre(z=1e-2))
    assert np.all(soft < 0.05)
    # ten times softer bristles: ten times smaller share, to the few % the 1 + Z H_fv
    # of the denominator still adds at these shares
    assert np.allclose(soft / softer, 10.0, rtol=0.06)
    h = p.at_frequencies(FREQS).engine.h_fv
    law = plant_lugre(z=1e-3)
    z = law.sigma0 / (2j * math.pi * np.asarray(FREQS)) + law.sigma1 + law.sigma2
    assert np.allclose(soft, np.abs(z * h), rtol=0.06)


def test_lugre_contact_scales_the_quench_and_is_off_by_default():
    """On the 70-m LuGre axis the option lowers the predicted quench by the share at the
    chosen frequency (the knee of the simulated error curve lay there,
    docs/guide/design-accuracy.md), and the default design is the former one."""
    m = member("70m-200Hz-lugre")
    model, law = build(m.key)
    assert DesignSettings().lugre_contact is False
    # the option scales the Karnopp prediction's bounds: the presliding prediction off
    off = select_dither(model, rate=m.rate, law=law, check_need=False, lugre_presliding=False)
    on = select_dither(model, rate=m.rate, law=law, check_need=False, lugre_contact=True,
                       lugre_presliding=False)
    assert on.feasible and off.feasible
    p = DitherPredictor(model, rate=m.rate, settings=on.settings)
    share = float(p.contact_ratio([on.frequency])[0])
    assert 0.0 < share < 1.0
    karnopp = DitherPredictor(model, rate=m.rate,
                              settings=replace(on.settings, lugre_contact=False))
    q_k = float(karnopp.at_frequencies([on.frequency]).engine.quench_amplitudes()[0])
    assert on.quench_amplitude == pytest.approx(share * q_k, rel=1e-9)
    slide = {c.name: c for c in on.constraints}["lugre_sliding"]
    slide_off = {c.name: c for c in off.constraints}["lugre_sliding"]
    assert slide.satisfied and "torque share" in slide.explanation
    assert "torque share" not in slide_off.explanation


def test_lugre_contact_must_be_a_bool():
    with pytest.raises(ParameterError, match="lugre_contact"):
        DesignSettings(lugre_contact="yes")
