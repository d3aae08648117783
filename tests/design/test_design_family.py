"""The design on a family of axes that are not the GBT model (tests/design/family.py):
what the family spans, the start-up remainder of the averaged loop against the
reference simulator, the quench and drive constraints, the notes on what the design
cannot check, and which limit-cycle verdict holds when the methods disagree.

The accuracy figures of the whole family (chosen against simulated sweeps) are the
benchmark benchmarks/bench_design_family.py (docs/guide/design-accuracy.md).
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from tests.design.family import FAMILY, build, design, member
from toolkit.analysis.limitcycle import predict_limit_cycle
from toolkit.core.units import DEG, MDEG
from toolkit.design.agreement import method_agreement
from toolkit.design.predictor import DitherPredictor
from toolkit.design.selection import DesignSettings, select_dither


def test_the_family_spans_what_the_accuracy_claim_covers():
    """At least eight axes, not the GBT model, with 100 Hz-1 kHz controllers, highest
    structural modes from 3 to 20 Hz (lowest 1 Hz), the three friction laws and both a
    sliding and a stick-slipping start; a 64-m axis at 250 Hz and a 20-m axis at 1 kHz."""
    models = {m.key: build(m.key)[0] for m in FAMILY}
    assert len({m.toml for m in FAMILY}) >= 8
    assert not any(mdl.name.startswith("GBT") for mdl in models.values())
    rates = sorted(mdl.sample_rate for mdl in models.values())
    assert rates[0] == 100.0 and rates[-1] == 1000.0
    top = [max(mdl.value("mode_frequency")) for mdl in models.values()]
    low = [min(mdl.value("mode_frequency")) for mdl in models.values()]
    assert min(top) <= 3.0 and max(top) >= 20.0 and min(low) <= 1.0
    assert {m.law for m in FAMILY} == {"karnopp", "stribeck", "lugre"}
    assert models["64m-250Hz"].sample_rate == 250.0
    assert models["20m-1kHz"].sample_rate == 1000.0
    # each at its member's rate (the designs test_a_sliding_axis_... reads)
    needed = {design(k)[1].needed for k in ("20m-1kHz", "20m-1kHz-slow")}
    assert needed == {True, False}  # the same axis slides at 0.3 and cycles at 0.05 mdeg/s


def test_every_member_gets_a_feasible_design_inside_its_constraints():
    """Each member's design is feasible and meets the quench margin and the drive limit
    it states."""
    for m in FAMILY:  # the nominal designs test_design_robust reads too
        _, d = design(m.key, check_need=False)
        assert d.feasible, (m.key, d.reason)
        assert d.quench_amplitude is not None
        assert d.amplitude >= d.settings.quench_margin * d.quench_amplitude * (1 - 1e-9)
        assert d.amplitude <= d.settings.max_amplitude * (1 + 1e-12)
        assert all(c.satisfied for c in d.constraints), m.key


def test_the_drive_limit_bounds_the_amplitude_and_only_it():
    """Without the drive limit and the delivery bound the design runs off to the
    sampling limit, where the simulated error keeps falling: with a dither of over
    5 deg/s on the compliant-drive GBT variant (measured 14.9 deg/s) and above the
    limit on the built-in model (1.45 deg/s); the drive limit alone holds each at
    1 deg/s or below."""
    from toolkit.models.telescope import gbt, gbt_soft_drive

    for model, least in ((gbt_soft_drive(), 5 * DEG), (gbt(), 1 * DEG)):
        free = select_dither(model, rate=0.3 * MDEG, check_need=False, max_amplitude=None,
                             min_delivery=0.0)
        held = select_dither(model, rate=0.3 * MDEG, check_need=False, min_delivery=0.0)
        assert free.amplitude > least and "drive" not in [c.name for c in free.constraints]
        assert free.frequency == pytest.approx(100.0)  # sample_rate / samples_per_period
        assert held.amplitude <= 1.0 * DEG


@pytest.mark.slow
def test_the_averaged_start_up_remainder_matches_the_simulator_on_the_knee():
    """On the built-in GBT-like model (stiff drives) at 94 Hz and 0.335 deg/s, where
    the error is the start-up remainder (over 99 % of the predicted error), the averaged
    loop's step response from rest predicts the simulated window maximum within 40 %, where the
    stuck-start model (``transient_model="breakaway"``) overstates it more than three
    times (measured: 299 and 1046 against 323 udeg simulated)."""
    from toolkit.friction.dither import Dither
    from toolkit.simulation.protocol import PAPER_RUN
    from toolkit.simulation.simulator import simulate_batch
    from toolkit.simulation.steps import step_for

    model, _ = build("gbt")
    rate, f0, d0 = 0.3 * MDEG, 93.97, 0.3352 * DEG
    inputs = {"rate": rate, "dither": Dither(d0, f0, "sine")}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        dt = step_for(model.plant, model.friction, dt=None, inputs=inputs)
        sim = simulate_batch(model.plant, [{"inputs": inputs}], PAPER_RUN.duration, dt=dt,
                             workers=1, friction=model.friction,
                             summary=PAPER_RUN.window).max_abs("cross_elevation_error")[0]
    new = DitherPredictor(model, rate=rate).evaluate([d0], [f0], exact_decay=True)
    old = DitherPredictor(model, rate=rate, settings=DesignSettings(
        transient_model="breakaway")).evaluate([d0], [f0], exact_decay=True)
    p_new = float(new.cross_elevation_error[0, 0])
    p_old = float(old.cross_elevation_error[0, 0])
    assert float(new.transient[0, 0]) > 0.5 * p_new  # the remainder is what is tested
    assert 1 / 1.4 < p_new / sim < 1.4
    assert p_old / sim > 3.0


def test_a_sliding_axis_is_told_it_needs_no_dither_with_the_numbers():
    """The 20-m axis at 0.3 mdeg/s slides without a dither: the design says so in its
    notes, with the steady sliding error and the dither's predicted error, and every
    design states the target it cannot check without a simulation."""
    _, d = design("20m-1kHz")  # at the member's rate, 0.3 mdeg/s
    assert d.needed is False
    text = " ".join(d.notes)
    assert "no dither needed" in text and "rad" in text
    assert any(n.startswith("target:") and "1.5 x" in n for n in d.notes)
    _, slow = design("20m-1kHz-slow")  # the same axis file at 0.05 mdeg/s
    assert slow.needed is True
    assert not any("no dither needed" in n for n in slow.notes)


def test_a_choice_near_the_predicted_quench_is_flagged():
    """With the quench margin at 1 the choice sits within the measured spread of the
    predicted quench on an axis whose leakage rises steeply above it, and the design
    says the wheel may still stick; at the default margin it does not."""
    from toolkit.design.choice import QUENCH_SPREAD

    model, _ = build("64m-250Hz")
    for rule in ("dwell", "breakaway"):
        at = select_dither(model, rate=member("64m-250Hz").rate, check_need=False,
                           quench_margin=1.0, quench_rule=rule)
        assert at.amplitude / at.quench_amplitude < 1.0 + QUENCH_SPREAD[rule]
        assert any("may still stick" in n for n in at.notes)


def test_where_the_methods_disagree_the_exact_one_holds():
    """The 20-m axis at 0.3 mdeg/s: the describing function predicts a stable cycle,
    the exact method converges on steady sliding; the comparison says the exact
    method holds. On the GBT model both find the cycle and agree."""
    model, _ = build("20m-1kHz")
    rate = member("20m-1kHz").rate
    ex = predict_limit_cycle(model, rate=rate, method="exact", samples=None)
    df = predict_limit_cycle(model, rate=rate, method="df", samples=None)
    assert df.exists and str(ex.motion) == "sliding"
    a = method_agreement(exact=ex, df=df)
    assert not a["agree"] and a["holds"] == "exact" and "holds" in a["text"]
    gbt_model, _ = build("gbt")
    ex = predict_limit_cycle(gbt_model, rate=0.3 * MDEG, method="exact", samples=None)
    df = predict_limit_cycle(gbt_model, rate=0.3 * MDEG, method="df", samples=None)
    assert method_agreement(exact=ex, df=df)["agree"]


def test_quench_amplitudes_bracket_the_breakaway_bound():
    """With the breakaway rule the predicted quench amplitude is where the breakaway
    torque crosses its bound: just below it the bound fails, just above it holds."""
    model, _ = build("45m-400Hz-stribeck")
    p = DitherPredictor(model, rate=member("45m-400Hz-stribeck").rate,
                        settings=DesignSettings(quench_rule="breakaway"))
    q = p.engine.quench_amplitudes()
    assert np.all(np.isfinite(q))
    ev = p.evaluate([0.99 * q[5], 1.01 * q[5]], [p.frequencies[5]])
    assert np.asarray(ev.breakaway)[0, 0] < p.torque_required <= np.asarray(ev.breakaway)[0, 1]


def test_dwell_quench_brackets_the_held_fraction():
    """With the dwell rule (the default) the predicted quench amplitude is where the
    wheel's predicted hold at its reversals falls to 5 % of the period: just below it
    the hold is longer, just above it shorter, at every candidate frequency; the hold
    falls with the amplitude."""
    from toolkit.design.dwell import QUENCH_DWELL, held_fractions

    model, _ = build("34m-100Hz")
    p = DitherPredictor(model, rate=member("34m-100Hz").rate)
    assert p.settings.quench_rule == "dwell"
    q = p.engine.quench_amplitudes()
    assert np.all(np.isfinite(q))
    for r in range(p.frequencies.size):
        one = p.at_frequencies([p.frequencies[r]]).engine
        lo, hi = held_fractions(one, [0.99 * q[r], 1.01 * q[r]])[0]
        assert lo > QUENCH_DWELL >= hi
    held = held_fractions(p.at_frequencies([9.0]).engine, q.min() * np.geomspace(0.3, 2, 9))[0]
    assert np.all(np.diff(held) <= 0) and held[0] > 2 * QUENCH_DWELL and held[-1] == 0.0


def test_the_breakaway_rule_gives_the_former_designs():
    """With ``quench_rule="breakaway"`` the designs are those recorded before the dwell
    rule (benchmarks/results/design_family.json of that run, to the last digit), its
    margins 1.03 and 1.22; a LuGre law keeps that rule by default."""
    recorded = {  # chosen deg/s, Hz, predicted quench deg/s
        "34m-100Hz": (0.12024298487476118, 9.0, 0.11669959662055805),
        "64m-250Hz": (0.04414638261746031, 24.6601395186561, 0.04283943702139263),
        "25m-1kHz-stribeck": (0.10722030042685943, 96.72762431953439, 0.08782644197521816),
    }
    for key, (amp, freq, quench) in recorded.items():
        model, law = build(key)
        d = select_dither(model, rate=member(key).rate, law=law, check_need=False,
                          quench_rule="breakaway")
        assert (d.amplitude / DEG, d.frequency, d.quench_amplitude / DEG) == pytest.approx(
            (amp, freq, quench), rel=1e-12, abs=0.0), key
        assert DesignSettings(law=law).quench_rule == "dwell"  # the default for these laws
    model, law = build("70m-200Hz-lugre")
    assert DesignSettings(law=law).quench_rule == "breakaway"


@pytest.mark.slow
def test_the_dwell_rule_predicts_the_simulated_hold_and_quench_on_the_34m_axis():
    """On the 34-m, 100 Hz axis at 9 Hz (the dither frequency below the wheel's own
    resonance on its mounting) the simulated wheel is held briefly at every reversal
    over a wide range of amplitudes. Two runs that bracket the simulated quench (the
    stuck fraction falls through 5 % between 0.0817 and 0.0902 deg/s): the dwell
    rule's held fraction is the simulated stuck fraction within 0.03 (absolute; the
    accuracy study's sweep: 0.083 and 0.067 against 0.059 and 0.048), and its quench
    lies within 25 % of every amplitude of the bracket, where the breakaway rule's is
    more than 1.25 times its upper end (measured 1.33 x the simulated quench)."""
    from toolkit.design.dwell import QUENCH_DWELL, held_fractions
    from toolkit.friction.dither import Dither
    from toolkit.simulation.protocol import PAPER_RUN
    from toolkit.simulation.simulator import simulate_batch
    from toolkit.simulation.steps import step_for

    model, _ = build("34m-100Hz")
    rate = member("34m-100Hz").rate
    p = DitherPredictor(model, rate=rate).at_frequencies([9.0])
    amps = np.array([0.0817, 0.0902]) * DEG
    stuck = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for a in amps:
            inputs = {"rate": rate, "dither": Dither(float(a), 9.0, "sine")}
            dt = step_for(model.plant, model.friction, dt=None, inputs=inputs)
            stuck.append(float(simulate_batch(
                model.plant, [{"inputs": inputs}], PAPER_RUN.duration, dt=dt, workers=1,
                friction=model.friction, summary=PAPER_RUN.window).stuck_fraction[0]))
    held = held_fractions(p.engine, amps)[0]
    assert np.all(np.abs(held - np.array(stuck)) < 0.03), (held, stuck)
    assert stuck[0] > QUENCH_DWELL > stuck[1]  # the simulated quench lies between them
    q = float(p.engine.quench_amplitudes()[0])
    assert 0.75 * amps[1] < q < 1.25 * amps[0]  # within 25 % of every point between
    old = DitherPredictor(model, rate=rate, settings=DesignSettings(
        quench_rule="breakaway")).at_frequencies([9.0])
    assert float(old.engine.quench_amplitudes()[0]) > 1.25 * amps[1]


def test_the_command_line_says_which_method_holds_and_what_the_design_misses(
        tmp_path, capsys):
    """``dither limit-cycle`` on the 20-m axis at 0.3 mdeg/s prints the verdict line and
    the JSON's ``agreement``; ``dither select`` prints the design's notes with units."""
    import json

    from tests.cli_helpers import run_main

    path = tmp_path / "axis20.toml"
    path.write_text(member("20m-1kHz").toml)
    args = ["--config", str(path), "--rate", "0.3mdeg/s"]
    status, out, err = run_main(["limit-cycle", *args], capsys)
    assert status == 0, err
    verdict = [ln for ln in out.splitlines() if ln.startswith("verdict: ")]
    assert len(verdict) == 1 and "exact method (steady sliding) holds" in verdict[0]
    status, out, err = run_main(["limit-cycle", *args, "--json"], capsys)
    data = json.loads(out)
    assert data["agreement"]["holds"] == "exact" and not data["agreement"]["agree"]
    status, out, err = run_main(["select", *args], capsys)
    assert status == 0, err
    notes = [ln for ln in out.splitlines() if ln.startswith("note: ")]
    assert any("no dither needed" in n and "mdeg" in n for n in notes)
    assert any(n.startswith("note: target:") for n in notes)
    status, out, err = run_main(["select", *args, "--json"], capsys)
    data = json.loads(out)
    assert any("no dither needed" in n for n in data["notes"])
    assert data["quench_amplitude"] > 0


def test_a_lugre_design_says_the_target_is_not_assured_for_that_law():
    """With the presliding prediction off, one LuGre axis missed the target in the
    accuracy study: such a design says so, with the figures; by default the note gives
    the presliding prediction's figures; a Karnopp design of the same axis has neither."""
    model, law = build("70m-200Hz-lugre")
    rate = member("70m-200Hz-lugre").rate
    d = select_dither(model, rate=rate, law=law, check_need=False, lugre_presliding=False)
    assert any("target is not assured for this law" in n and "7.82" in n for n in d.notes)
    _, d = design("70m-200Hz-lugre", check_need=False)  # the same law, axis and rate
    assert any(n.startswith("LuGre law, presliding prediction") and "1.36" in n
               for n in d.notes)
    k = select_dither(model, rate=member("70m-200Hz-lugre").rate, check_need=False)
    assert not any("LuGre" in n for n in k.notes)


def test_the_lugre_checks_are_their_base_axis_with_the_stated_contact():
    """The axes studied apart with a LuGre contact (the presliding prediction's check)
    are their base member's axis and rate with the named micro-slip: sigma0 = Tc r /
    microslip, so the 1 um contact on the built-in model is 5 times the 5 um one's."""
    from tests.design.family import LUGRE_CHECKS
    from toolkit.friction.laws import LuGre

    stiff = {}
    for key, (base, microslip) in LUGRE_CHECKS.items():
        model, law = build(key)
        base_model, _ = build(base)
        assert isinstance(law, LuGre) and member(key).law == "lugre"
        assert member(key).rate == member(base).rate and model.name == base_model.name
        stiff[key] = law.sigma0 * microslip
    assert stiff["gbt-lugre-1um"] == pytest.approx(stiff["gbt-lugre-5um"], rel=1e-12)
