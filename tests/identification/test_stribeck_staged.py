"""The staged Stribeck fit: the curve read off the logs' steady slides and breakaways,
then polished by the replays (toolkit/identification/stribeck_curve.py), on logs of a
non-GBT axis made by an independent simulation (the reference simulator at 0.125 ms with
the events located, four times finer than the fit's 0.5 ms, sampled at 1 kHz, with
sensor noise; tests/identification/log_helpers.py)."""

from __future__ import annotations

import numpy as np
import pytest

from tests.identification.log_helpers import AXIS_45M, breakaway, make_log, true_law
from toolkit.core.units import MDEG
from toolkit.errors import IdentificationWarning
from toolkit.friction.laws import Stribeck
from toolkit.identification.laws_fit import identify_law
from toolkit.identification.logs import log_from_columns
from toolkit.identification.search import replays
from toolkit.identification.stribeck_curve import curve_start, steady_points
from toolkit.models.telescope import from_toml

#: the Stribeck speed of the logs, rad/s of the wheels (0.42 mdeg/s of azimuth on this
#: axis: the rate steps below cross it)
VS = 2e-4


@pytest.fixture(scope="module")
def model(tmp_path_factory):
    path = tmp_path_factory.mktemp("axis") / "axis-45m.toml"
    path.write_text(AXIS_45M)
    return from_toml(path)


def truth_of(model):
    """Not the search's start: mu 0.0019 and a 1.4 (the axis file: 0.0015, 1.25), and a
    Stribeck speed ten times below the assumed one."""
    k = true_law(model)
    return Stribeck(Tc=k.Tc, Ts=k.Ts, vs=VS, vc=k.vc)


def steps(t):
    """0.2, 0.4, 0.8 mdeg/s for 4 s each (across vs, where the axis oscillates), then
    steady slides at 1.6 and 3.2 mdeg/s for 6 s each (wheel rates 3.8 and 7.6 vs)."""
    return MDEG * np.select([t < 4, t < 8, t < 12, t < 18], [0.2, 0.4, 0.8, 1.6], 3.2)


def staged_logs(model, law, seed):
    return [log_from_columns(make_log(model, steps, duration=24.0, seed=seed, law=law,
                                      fine=8, events=True), name="steps.csv"),
            log_from_columns(make_log(model, breakaway(0.05 * MDEG, 0.4 * MDEG),
                                      duration=10.0, seed=seed + 1, law=law, fine=8,
                                      events=True), name="breakaway.csv")]


@pytest.mark.slow
def test_the_steady_slides_give_the_coulomb_level(model):
    """Karnopp friction, slid at 1.6 and 3.2 mdeg/s from rest for 8 s each (the
    loop's ringing after each step lasts 3 to 4 s, the windows of it refused): one point
    per held command, at its wheel rate, the Coulomb level within 1 % (the loop's slow
    swing of the torque, about 1 %, averaged over the windows); vs not read (every
    slide is far above any Stribeck speed the points could bound)."""
    k = true_law(model)
    cols = make_log(model, lambda t: MDEG * np.where(t < 8, 1.6, 3.2), duration=16.0,
                    seed=4)
    reps = replays(model, [log_from_columns(cols, name="slides.csv")])
    pts = steady_points(model, reps)
    assert pts.shape[0] == 2
    rates = model.wheel_ratio * MDEG * np.array([1.6, 3.2])
    assert pts[:, 0] == pytest.approx(rates, rel=0.02)
    assert pts[:, 1] == pytest.approx([k.Tc, k.Tc], rel=0.01)
    start = {"Ts": 1.1 * k.Ts, "Tc": 0.8 * k.Tc, "vs": 1e-3, "sigma2": 0.0}
    curve = curve_start(model, reps, start, breakaway=False)
    assert curve.read == {"Ts": False, "Tc": True, "vs": False, "sigma2": False}
    assert curve.values["Tc"] == pytest.approx(k.Tc, rel=0.01)
    assert curve.values["vs"] == start["vs"] and curve.values["Ts"] == start["Ts"]


@pytest.mark.slow
def test_the_staged_stribeck_fit_recovers_the_law(model):
    """mu, a and vs within 3 % of the truth (measured, seed 1: see
    docs/guide/identify.md), the replays within the miss limit of the logs. The search
    still ends short of the cost's least (its replays miss the logs by about 2 noise
    levels, the truth's by 1.04), so the 95 % intervals, those of a quadratic cost
    about the point found, do not hold the truth and are not checked here."""
    truth = truth_of(model)
    # a fit that gives numbers, and says that its intervals may not hold the truth
    with pytest.warns(IdentificationWarning, match="may not hold the true values"):
        res = identify_law(model, staged_logs(model, truth, 1), law="stribeck")
    assert not any("not excited" in n for n in res.notes)
    rn = model.value("wheel_radius") * model.normal_force
    assert res.mu == pytest.approx(truth.Tc / rn, rel=0.03)
    assert res.a == pytest.approx(truth.Ts / truth.Tc, rel=0.03)
    assert res.values["vs"] == pytest.approx(VS, rel=0.03)
    for r in res.residuals:
        for sig in r.values():
            assert sig["rms"] < 3.0 * sig["noise"]
    # each of the curve's parameters is given a number
    assert all(res.identified[k] for k in ("Ts", "Tc", "vs"))


@pytest.mark.slow
def test_slides_far_above_vs_do_not_excite_vs_or_ts(model):
    """A log cut from steady slides at 3.2 and 4.8 mdeg/s, 3 s each (wheel rates 7.6
    and 11 vs, started sliding): the wheels never pass near vs nor stick, so vs and Ts are
    reported as not excited, with no number, and Tc is identified (measured: +0.001 %,
    inside its 95 % interval of +-0.085 %)."""
    import numpy.linalg as la

    truth = truth_of(model)
    pm = model.plant_matrices
    r0 = 3.2 * MDEG
    B = pm.B[:, [pm.friction, *pm.exogenous]]
    x0 = la.solve(pm.A, -B[:, 1] * r0) + truth.Tc * la.solve(pm.A, B[:, 0])
    cmd = lambda t: MDEG * np.where(t < 3, 3.2, 4.8)  # noqa: E731
    cols = make_log(model, cmd, duration=6.0, seed=7, law=truth, fine=8, events=True,
                    x0=x0)
    with pytest.warns(IdentificationWarning, match="not excited"):
        res = identify_law(model, [log_from_columns(cols, name="slides.csv")],
                           law="stribeck", start="steady", bootstrap=50)
    for key in ("vs", "Ts"):
        assert not res.identified[key] and res.values[key] is None, key
        assert any(n.startswith(f"{key} not excited") for n in res.notes)
    assert res.identified["Tc"]
    assert res.values["Tc"] == pytest.approx(truth.Tc, rel=0.01)
    lo, hi = res.intervals["Tc"]
    assert lo <= truth.Tc <= hi
