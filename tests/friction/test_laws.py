"""Friction laws beyond the paper's: Stribeck curve and LuGre, their presets and checks."""

import math

import numpy as np
import pytest

from toolkit.friction.karnopp import Karnopp
from toolkit.friction.laws import (
    GBT_MICROSLIP,
    LuGre,
    Stribeck,
    as_karnopp,
    lugre_canudas1995,
    lugre_gbt_like,
    stribeck_curve,
    stribeck_gbt_like,
)


def test_stribeck_curve_limits_and_shape():
    v = np.array([0.0, 1e-3, -1e-3, 1.0])
    g = stribeck_curve(v, 1.0, 1.5, 1e-3)
    assert g[0] == 1.5  # g(0) = Ts
    assert g[1] == g[2] == pytest.approx(1.0 + 0.5 * math.exp(-1.0), rel=1e-15)  # even
    assert g[3] == pytest.approx(1.0, abs=1e-300)  # g -> Tc far above vs
    assert np.all(np.diff(stribeck_curve(np.linspace(0, 0.004, 50), 1.0, 1.5, 1e-3)) < 0)


def test_stribeck_law_static_values():
    law = Stribeck(Tc=2.0, Ts=3.0, vs=0.1, delta=1.0, sigma2=0.5, vc=1e-4)
    assert law(0.1) == pytest.approx(-(2.0 + math.exp(-1.0) + 0.05), rel=1e-14)
    assert law(-0.1) == pytest.approx(2.0 + math.exp(-1.0) + 0.05, rel=1e-14)
    assert law(0.0, Td=2.5) == -2.5  # stuck below Ts
    assert law(0.0, Td=-9.0) == 3.0  # at most Ts
    assert law.karnopp == Karnopp(2.0, 3.0, 1e-4)


def test_lugre_steady_state_is_the_stribeck_law():
    law = lugre_canudas1995()
    v = np.array([-0.01, -1e-3, 2e-4, 5e-3, 0.1])
    z_ss = np.sign(v) * law.curve(v) / law.sigma0
    np.testing.assert_allclose(law.bristle_rate(v, z_ss), 0.0, atol=1e-15)
    np.testing.assert_allclose(law.force(v, z_ss), law.steady(v), rtol=1e-14)
    np.testing.assert_allclose(law.steady(v), law.stribeck.steady(v), rtol=0)


def test_canudas_preset_is_the_published_one():
    law = lugre_canudas1995()
    assert (law.sigma0, law.sigma1, law.sigma2) == (1e5, math.sqrt(1e5), 0.4)
    assert (law.Tc, law.Ts, law.vs, law.delta) == (1.0, 1.5, 1e-3, 2.0)
    assert law.contact_frequency(1.0) == pytest.approx(math.sqrt(1e5))


def test_gbt_like_presets_follow_the_model(model):
    law = lugre_gbt_like(model)
    r = model.value("wheel_radius")
    # the steady sliding deflection at the wheel rim is the stated micro-slip distance
    assert law.sliding_deflection * r == pytest.approx(GBT_MICROSLIP, rel=1e-12)
    assert (law.Tc, law.Ts, law.vc) == (model.friction.Tc, model.friction.Ts,
                                        model.friction.vc)
    J = model.value("wheel_inertia")
    assert law.sigma1 == pytest.approx(2 * 0.5 * math.sqrt(law.sigma0 * J), rel=1e-12)
    assert 20.0 < law.contact_frequency(J) / (2 * math.pi) < 40.0  # stated: near 28 Hz
    st = stribeck_gbt_like(model)
    assert st.vs * r == pytest.approx(1e-3) and st.karnopp == model.friction
    assert as_karnopp(st) == model.friction and as_karnopp(model.friction) is model.friction


@pytest.mark.parametrize("kw, name", [
    (dict(sigma0=0.0), "sigma0"), (dict(sigma0=-1.0), "sigma0"),
    (dict(sigma1=-1e-3), "sigma1"), (dict(sigma2=-0.1), "sigma2"),
    (dict(vs=0.0), "vs"), (dict(vs=-1e-3), "vs"), (dict(Ts=0.9), "Ts"),
    (dict(delta=0.0), "delta"), (dict(Tc=float("nan")), "Tc"), (dict(vc=0.0), "vc"),
])
def test_lugre_bad_parameters_name_the_parameter(kw, name):
    base = dict(sigma0=1e5, sigma1=316.0, sigma2=0.4, Tc=1.0, Ts=1.5, vs=1e-3)
    base.update(kw)
    with pytest.raises(ValueError, match=name):
        LuGre(**base)


@pytest.mark.parametrize("kw, name", [
    (dict(vs=0.0), "vs"), (dict(sigma2=-1.0), "sigma2"), (dict(Ts=0.5), "Ts"),
    (dict(vc=-1.0), "vc"), (dict(Tc=0.0), "Tc"), (dict(delta=-2.0), "delta"),
])
def test_stribeck_bad_parameters_name_the_parameter(kw, name):
    base = dict(Tc=1.0, Ts=1.5, vs=1e-3)
    base.update(kw)
    with pytest.raises(ValueError, match=name):
        Stribeck(**base)


def test_wrong_types_are_refused():
    with pytest.raises(TypeError, match="sigma0"):
        LuGre(sigma0="1e5", sigma1=1.0, sigma2=0.0, Tc=1.0, Ts=1.0, vs=1.0)
    with pytest.raises(TypeError, match="Karnopp"):
        Stribeck.from_karnopp(lugre_canudas1995(), vs=1e-3)
    with pytest.raises(TypeError, match="law"):
        as_karnopp(1.0)
    with pytest.raises(TypeError, match="TelescopeModel"):
        lugre_gbt_like(Karnopp(1.0, 1.2, 1e-3))
    with pytest.raises(ValueError, match="microslip"):
        from toolkit.models.telescope import gbt
        lugre_gbt_like(gbt(), microslip=0.0)
