"""The design's settling constraint on a sampled axis: the averaged loop's poles at the
sampling instants (hold and delay included), their decay ``log |z| / Ts``, against the
same loop built independently with python-control's discrete-time systems; and the
design reading them instead of the continuous loop's."""

from __future__ import annotations

import numpy as np
import pytest

from tests.example_axes import AXIS_34M, AXIS_70M
from tests.lazy import ct
from toolkit.core.units import DEG, MDEG
from toolkit.design.predictor import DitherPredictor
from toolkit.design.selection import select_dither
from toolkit.linear.averaged import LinearLoop
from toolkit.models import servo, servo_response
from toolkit.models.schema import OUTPUTS
from toolkit.models.telescope import from_toml, gbt

SAMPLED = 'controller = "sampled"\n'
#: the outputs the design's settling constraint watches on these axes
WATCHED = ["velocity", "cross_elevation_error"]


def _independent_decay(model, k):
    """Largest ``log |z| / Ts`` (1/s) among the poles of ``model``'s sampled loop with
    the viscous friction ``T = k v`` closed, built with python-control alone: the
    continuous mechanics with the friction closed by ``ct.interconnect``, held and
    sampled by ``ct.sample_system(..., method="zoh")``, the two PI loops sampled the
    same way, the delay as ``z^-d``; every pole counts but the delay line's at 0."""
    mech = servo.mechanics(model)
    Ts = 1.0 / model.sample_rate
    d = round(model.value("computation_delay") * model.sample_rate)
    iv = OUTPUTS.index("velocity")
    G = ct.ss(mech.A, mech.B[:, 0:2], np.vstack([mech.C[iv], mech.S]), np.zeros((3, 2)),
              inputs=["friction", "drive"], outputs=["velocity", "encoder", "motor"])
    visc = ct.ss([], [], [], [[k]], inputs=["velocity"], outputs=["friction"])
    Gk = ct.interconnect([G, visc], inplist=["drive"], outlist=["encoder", "motor"])
    Gd = ct.sample_system(Gk, Ts, method="zoh")
    Gd = ct.ss(Gd.A, Gd.B, Gd.C, Gd.D, Ts, inputs=["drive"], outputs=["encoder", "motor"])
    g = model.gains

    def pi(p, i, inp, out):
        s = ct.ss(ct.sample_system(ct.tf([p, i], [1, 0]), Ts, method="zoh"))
        return ct.ss(s.A, s.B, s.C, s.D, Ts, inputs=[inp], outputs=[out])

    Cp = pi(g["position_p"], g["position_i"], "encoder", "u_pos")
    mix = ct.ss([], [], [], [[-model.wheel_ratio, -1.0]], Ts, inputs=["u_pos", "motor"],
                outputs=["eps"])
    Cr = pi(g["rate_p"], g["rate_i"], "eps", "command")
    dl = ct.ss(ct.tf([1], [1] + [0] * d, Ts)) if d else ct.ss([], [], [], [[1.0]], Ts)
    dl = ct.ss(dl.A, dl.B, dl.C, dl.D, Ts, inputs=["command"], outputs=["drive"])
    loop = ct.interconnect([Gd, Cp, mix, Cr, dl], inplist=["drive"], outlist=["encoder"],
                           check_unused=False)
    z = np.linalg.eigvals(loop.A)
    z = z[np.abs(z) > 1e-9]
    return float(np.log(np.abs(z)).max() / Ts)


@pytest.fixture(scope="module")
def axes(tmp_path_factory):
    d = tmp_path_factory.mktemp("axes")
    texts = {
        "gbt": 'name = "GBT-like, sampled"\nbase = "gbt"\n[parameters]\n'
               'sample_rate = "250 Hz"\ncomputation_delay = "1 sample"\n' + SAMPLED,
        "70m": AXIS_70M + SAMPLED + 'computation_delay = "1 sample"\n',
        # the 34-m axis at 500 Hz (at its own 100 Hz a delay destabilises its rate loop)
        "34m": AXIS_34M.replace('"100 Hz"', '"500 Hz"') + SAMPLED
        + 'computation_delay = "2 samples"\n',
    }
    out = {}
    for name, text in texts.items():
        (d / f"{name}.toml").write_text(text)
        out[name] = from_toml(d / f"{name}.toml")
    return out


@pytest.mark.parametrize("axis", ["gbt", "70m", "34m"])
def test_sampled_decay_matches_python_control(axes, axis):
    """The sampled averaged loop's slowest decay equals python-control's on the same
    loop built independently, from the friction-free loop to gains of 1e7 N m s/rad
    (a dither's wheel amplitude of a few mdeg/s): to 1e-9 relative (measured below
    2e-11: two eigenvalue problems of the same 17-20 states, conditioned alike)."""
    model = axes[axis]
    assert model.controller == "sampled" and model.delay_samples >= 1
    for k in (0.0, -1e3, -1e5, -1e6, -1e7):
        ours = servo_response.sampled_decay(model, k, outputs=WATCHED)
        ref = _independent_decay(model, k)
        assert ours == pytest.approx(ref, rel=1e-9, abs=1e-12)


@pytest.mark.parametrize("axis", ["gbt", "70m"])
def test_design_settling_reads_the_sampled_loop(axes, axis):
    """The design's settling constraint of a sampled axis is the sampled loop's: at
    every grid point the predictor's decay rate is the sampled loop's at that point's
    gain (to 1e-12 relative: the same computation), it differs from the continuous
    loop's at the same gains, and the settling region is where it is negative."""
    model = axes[axis]
    rate = 0.3 * MDEG
    amps = np.geomspace(0.02, 2.0, 6) * DEG
    freqs = [10.0, 20.0, 30.0]
    ev = DitherPredictor(model, rate=rate).evaluate(amps, freqs, exact_decay=True)
    k = np.asarray(ev.viscous_gain)
    nz = k != 0
    assert nz.sum() >= 12
    ref = np.array([servo_response.sampled_decay(model, ki, outputs=WATCHED)
                    for ki in k[nz]])
    np.testing.assert_allclose(np.asarray(ev.decay)[nz], ref, rtol=1e-12)
    assert np.array_equal(ev.masks["settling"][nz], ref < 0.0)
    # the continuous loop at the same gains (the model's continuous plant) is another
    loop = LinearLoop(model.plant)
    Bf, Cv = loop.B[:, loop.i_f], loop.C[loop.o_v]
    sig_c = np.array([np.linalg.eigvals(loop.A + ki * np.outer(Bf, Cv)).real.max()
                      for ki in k[nz]])
    assert np.max(np.abs(sig_c - ref)) > 1e-4  # 70-m at 200 Hz: 5.9e-4 1/s


def test_continuous_settling_is_untouched():
    """A continuous axis's decay is still its continuous loop's largest real part."""
    model = gbt()
    ev = DitherPredictor(model, rate=0.3 * MDEG).evaluate(
        np.geomspace(0.05, 1.0, 4) * DEG, [20.0, 30.0], exact_decay=True)
    loop = LinearLoop(model.plant)
    Bf, Cv = loop.B[:, loop.i_f], loop.C[loop.o_v]
    k = np.asarray(ev.viscous_gain)
    for kk, sig in zip(k.ravel(), np.asarray(ev.decay).ravel(), strict=True):
        if kk != 0:
            ref = np.linalg.eigvals(loop.A + kk * np.outer(Bf, Cv)).real.max()
            assert sig == pytest.approx(ref, rel=1e-9, abs=1e-12)


def test_unstable_sampled_loop_has_no_settling_design(tmp_path):
    """The 34-m axis at its own 100 Hz with a sample of delay: its sampled rate loop is
    unstable (its 12 Hz gear mode, tests/models/test_servo.py), which the continuous
    loop's settling test did not see (the design was feasible). On the sampled loop
    the design has no settling region and names it, its slowest pole growing."""
    path = tmp_path / "a34.toml"
    path.write_text(AXIS_34M + SAMPLED + 'computation_delay = "1 sample"\n')
    model = from_toml(path)
    assert not model.margins().stable
    d = select_dither(model, rate=0.3 * MDEG)
    assert not d.feasible
    assert "settling" in d.reason
    ev = DitherPredictor(model, rate=0.3 * MDEG).evaluate(
        np.geomspace(0.05, 1.0, 4) * DEG, [20.0, 30.0], exact_decay=True)
    k = np.asarray(ev.viscous_gain)
    assert np.all(np.asarray(ev.decay)[k != 0] > 0.0)
    assert not np.asarray(ev.masks["settling"]).any()
    # the same axis sampled without delay settles
    ok = from_toml(path, computation_delay=0.0)
    assert ok.margins().stable
    assert select_dither(ok, rate=0.3 * MDEG).feasible


def test_sampled_start_transient_is_the_sampled_step_response():
    """The design's start-up transient of a sampled axis is the sampled averaged loop's
    step response to the tracking rate less its steady state, as python-control's
    forced response of the same discrete system gives it (to 1e-6 relative: a modal
    sum against 10 000 recursions), over the design's window."""
    model = gbt(controller="sampled", sample_rate=250.0, computation_delay=1 / 250)
    rate, k, t0, t1 = 0.3 * MDEG, -1e6, 35.0, 40.0
    peak = servo_response.sampled_start_transient(model, k, rate=rate,
                                                  outputs=["cross_elevation_error"],
                                                  t0=t0, t1=t1)[0]
    sysd = servo.sampled_systems(model, friction_gain=-k)["closed_loop"]
    n = int(round(t1 * 250)) + 1
    T = np.arange(n) / 250.0
    resp = ct.forced_response(sysd, T, np.vstack([np.full(n, rate), np.zeros(n)]))
    y = np.asarray(resp.outputs)[OUTPUTS.index("cross_elevation_error")]
    ss = np.asarray(ct.dcgain(sysd))[OUTPUTS.index("cross_elevation_error"), 0] * rate
    idx = np.unique(np.round(np.linspace(t0, t1, 101) * 250)).astype(int)
    ref = np.abs(y[idx] - ss).max()
    assert peak == pytest.approx(ref, rel=1e-6)


def test_sampled_start_transient_converges_to_continuous():
    """Without delay, the design's start transient on the sampled loop tends to the
    continuous loop's as the sample rate grows, tenfold per decade (the hold's lag and
    the sampled PI's error are first order in Ts): the largest relative difference over
    the grid measured 1.2e-2 and 1.2e-3 at 10 and 100 kHz on the built-in model."""
    amps = np.geomspace(0.05, 1.0, 3) * DEG
    cont = DitherPredictor(gbt(), rate=0.3 * MDEG).evaluate(amps, [20.0, 30.0],
                                                            exact_decay=True)
    ref = np.asarray(cont.transient)
    errs = []
    for fs in (1e4, 1e5):
        ev = DitherPredictor(gbt(controller="sampled", sample_rate=fs), rate=0.3 * MDEG
                             ).evaluate(amps, [20.0, 30.0], exact_decay=True)
        errs.append(float(np.max(np.abs(np.asarray(ev.transient) - ref) / ref)))
    assert errs[1] < errs[0] / 5 and errs[1] < 2e-3
