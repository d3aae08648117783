"""The presliding prediction of a LuGre contact (toolkit.design.presliding) and the design
option that uses it (lugre_presliding), on the family's 15-m LuGre axis and a small
two-mass plant (neither is the GBT model)."""

import math
import warnings

import numpy as np
import pytest

from tests.design.family import build, member
from tests.design.test_design_plants import two_mass_plant
from tests.design.test_law_validation import KARNOPP, RATE, plant_lugre
from toolkit.core.units import DEG
from toolkit.design.predictor import DitherPredictor
from toolkit.design.presliding import PreslidingTerms, maxwell_decay, presliding_terms
from toolkit.design.selection import DesignSettings, select_dither
from toolkit.design.settings import with_options
from toolkit.errors import ParameterError

FREQS = [15.0, 20.0, 30.0]
KEY = "15m-250Hz-lugre"


@pytest.fixture(scope="module")
def axis15():
    model, law = build(KEY)
    return model, law, member(KEY).rate


def _predictor(plant, law, **opts):
    return DitherPredictor(plant, KARNOPP, rate=RATE, settings=with_options(
        None, law=law, **opts))


def test_off_with_the_option_off_or_without_a_lugre_law():
    """On by default with a LuGre law; no terms with the option off or without a LuGre
    law: the design is then the Karnopp prediction's, number for number."""
    plant = two_mass_plant()
    p = _predictor(plant, plant_lugre(), lugre_presliding=False)
    assert presliding_terms(p.engine, p.settings, Ts=p.Ts) is None
    p = _predictor(plant, None, lugre_presliding=True)
    assert presliding_terms(p.engine, p.settings, Ts=p.Ts) is None
    assert DesignSettings().lugre_presliding is True
    assert presliding_terms(_predictor(plant, plant_lugre()).engine,
                            DesignSettings(law=plant_lugre()), Ts=p.Ts) is not None


def test_a_stiff_contact_holds_the_wheel_and_a_soft_one_frees_it():
    """Bristles far stiffer than the axis at the wheel: the wheel's dither amplitude
    tends to 0 and each output to the held wheel's response ``H_dy - H_fy H_dv / H_fv``;
    a soft contact leaves the free response ``H_dy``."""
    plant = two_mass_plant()
    p = _predictor(plant, plant_lugre(z=1e-15), lugre_presliding=True)
    eng = p.at_frequencies(FREQS).engine
    stiff = PreslidingTerms(eng, plant_lugre(z=1e-15), Ts=p.Ts)
    c = np.abs(eng.coef[0])
    H = eng.H[:, 0]
    free_v = np.abs(H[:, 0, 0]) * c
    assert np.all(stiff.wheel < 1e-4 * free_v)
    j = eng.outs.index("cross_elevation_error")
    held = np.abs(H[:, j, 0] - H[:, j, 1] * H[:, 0, 0] / H[:, 0, 1]) * c
    assert np.allclose(stiff.outputs["cross_elevation_error"], held, rtol=1e-3)
    soft = PreslidingTerms(eng, plant_lugre(z=1e3), Ts=p.Ts)
    assert np.allclose(soft.wheel, free_v, rtol=1e-3)
    assert np.allclose(soft.outputs["cross_elevation_error"], np.abs(H[:, j, 0]) * c,
                       rtol=1e-3)


def test_smooth_image_tends_to_the_free_loop_for_a_large_dither(axis15):
    """A large wheel dither makes the image's damper vanish (and with the bristle's rate
    its damping sigma1): the averaged loop is then the friction-free loop with sigma2,
    whose slowest pole it must reproduce; a small one (1e-4 rad/s at the wheel) all but
    holds the wheel on the bristle spring, and the loop (the servo's integrators
    winding against the spring through the damper) is unstable on this axis."""
    model, law, rate = axis15
    p = DitherPredictor(model, rate=rate, settings=with_options(
        None, law=law, lugre_presliding=True))
    loop = p.engine.loop
    Bf, Cv = loop.B[:, loop.i_f], loop.C[loop.o_v]
    free = np.linalg.eigvals(loop.A - law.sigma2 * np.outer(Bf, Cv))
    big = float(maxwell_decay(loop, law, Ts=p.Ts, wheel=[1.0])[0])
    assert big == pytest.approx(free.real.max(), rel=0.02)
    assert float(maxwell_decay(loop, law, Ts=p.Ts, wheel=[1e-4])[0]) > 0.0


def test_quench_is_where_the_image_loop_turns_stable(axis15):
    """The presliding quench at a frequency is the amplitude where the averaged loop's
    slowest pole crosses zero: unstable 5 % below it, stable 5 % above."""
    model, law, rate = axis15
    p = DitherPredictor(model, rate=rate, settings=with_options(
        None, law=law, lugre_presliding=True)).at_frequencies([18.0])
    t = presliding_terms(p.engine, p.settings, Ts=p.Ts)
    q = float(t.quench[0])
    assert np.isfinite(q) and t.wheel[0] * q < t.sliding[0]
    below, above = t.decay([0.95 * q, 1.05 * q])[0]
    assert below > 0.0 > above


def test_design_on_the_15m_axis_does_not_slide_the_contact(axis15):
    """With the option the design on the 15-m LuGre axis is a presliding dither (its
    wheel amplitude below the sliding one, no sliding check), above its quench, and
    its predicted error is the linear response plus the decayed remainder; with it off
    the design is the Karnopp prediction's (the sliding check's 0.1546 deg/s at 18 Hz)."""
    model, law, rate = axis15
    d = select_dither(model, rate=rate, law=law, lugre_presliding=True, check_need=False)
    names = {c.name: c for c in d.constraints}
    assert "lugre_sliding" not in names
    assert names["presliding"].satisfied and names["presliding"].value < names[
        "presliding"].bound
    assert names["quench"].satisfied and d.amplitude > d.quench_amplitude
    assert names["settling"].value < 0.0
    p = DitherPredictor(model, rate=rate, settings=d.settings).at_frequencies([d.frequency])
    t = presliding_terms(p.engine, p.settings, Ts=p.Ts)
    fast = float(t.outputs["cross_elevation_error"][0]) * d.amplitude
    assert d.predicted_cross_elevation_error == pytest.approx(fast + d.transient, rel=1e-9)
    off = select_dither(model, rate=rate, law=law, check_need=False, lugre_presliding=False)
    assert off.amplitude / DEG == pytest.approx(0.1546, rel=1e-3)
    assert off.frequency == pytest.approx(18.0)


def test_lugre_presliding_must_be_a_bool():
    with pytest.raises(ParameterError, match="lugre_presliding"):
        DesignSettings(lugre_presliding="yes")


@pytest.mark.slow
def test_simulated_slow_cycle_grows_below_the_quench_and_decays_above(axis15):
    """Against the reference simulator on the 15-m axis at 18 Hz: the slow part of the
    cross-elevation error (averaged over a dither period) grows from 20-30 s to 30-40 s
    at 0.8 x the predicted quench and decays at 1.25 x (the accuracy study found the
    simulated quench 0.94 x the predicted, docs/guide/design-accuracy.md)."""
    from toolkit.friction.dither import Dither
    from toolkit.simulation import steps
    from toolkit.simulation.simulator import simulate

    model, law, rate = axis15
    p = DitherPredictor(model, rate=rate, settings=with_options(
        None, law=law, lugre_presliding=True)).at_frequencies([18.0])
    q = float(presliding_terms(p.engine, p.settings, Ts=p.Ts).quench[0])
    growth = []
    for a in (0.8 * q, 1.25 * q):
        dither = Dither(a, 18.0, "sine")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            dt = steps.step_for(model.plant, law, dt=None,
                                inputs={"rate": rate, "dither": dither})
            r = simulate(model.plant, law, 40.0, dt=dt, inputs={"rate": rate,
                                                                "dither": dither})
        x, tt = np.asarray(r["cross_elevation_error"]), np.asarray(r.t)
        n = int(round(1.0 / (18.0 * dt)))
        slow = np.convolve(x, np.ones(n) / n, mode="same")
        late = np.abs(slow[(tt >= 30.0) & (tt < 40.0 - 1 / 18.0)]).max()
        early = np.abs(slow[(tt >= 20.0) & (tt < 30.0)]).max()
        growth.append(late / early)
    assert growth[0] > 1.0 > growth[1]
    assert math.isfinite(q)


def test_a_presliding_design_says_what_was_checked(axis15):
    """With the option the LuGre note gives the study's figures for the presliding
    prediction, not the miss of the Karnopp one."""
    model, law, rate = axis15
    d = select_dither(model, rate=rate, law=law, lugre_presliding=True, check_need=False)
    note = [n for n in d.notes if n.startswith("LuGre law")]
    assert len(note) == 1 and "presliding prediction" in note[0] and "1.19" in note[0]
    assert "not assured" not in note[0]
