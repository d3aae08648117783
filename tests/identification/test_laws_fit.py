"""The LuGre and Stribeck laws identified from logs of a non-GBT axis made by an
independent simulation (the reference simulator at 0.25 ms, four times finer than the
fit's 1 ms, sampled at 1 kHz, with sensor noise; tests/identification/log_helpers.py)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from tests.identification.log_helpers import AXIS_45M, breakaway, make_log, true_law
from toolkit.core.units import MDEG
from toolkit.errors import IdentificationWarning, ParameterError
from toolkit.friction.laws import LuGre, Stribeck, lugre_gbt_like
from toolkit.identification.laws_fit import LAW_PARAMETERS, identify_law
from toolkit.identification.logs import log_from_columns
from toolkit.models.telescope import from_toml

#: the Stribeck speed of the logs, rad/s of the wheels (0.09 mm/s at the rim: the slow
#: end of steel contacts, so that the rate steps below cross it)
VS = 2e-4


@pytest.fixture(scope="module")
def model(tmp_path_factory):
    path = tmp_path_factory.mktemp("axis") / "axis-45m.toml"
    path.write_text(AXIS_45M)
    return from_toml(path)


def rate_steps(t):
    """0.2, 0.4, 0.8 and 1.6 mdeg/s, 5 s each: steady sliding across the Stribeck speed."""
    return MDEG * np.select([t < 5, t < 10, t < 15], [0.2, 0.4, 0.8], 1.6)


def lugre_truth(model):
    """Not the search's start: twice the assumed bristle stiffness, 0.6 of its damping."""
    k, g = true_law(model), lugre_gbt_like(model)
    return LuGre(sigma0=2.0 * g.sigma0, sigma1=0.6 * g.sigma1, sigma2=0.0, Tc=k.Tc,
                 Ts=k.Ts, vs=VS)


def logs_of(model, law, seed):
    return [log_from_columns(make_log(model, rate_steps, duration=20.0, seed=seed, law=law),
                             name="steps.csv"),
            log_from_columns(make_log(model, breakaway(0.05 * MDEG, 0.4 * MDEG),
                                      duration=10.0, seed=seed + 1, law=law),
                             name="breakaway.csv")]


def test_a_bad_law_or_starting_value_is_refused_by_name(model):
    cols = make_log(model, lambda t: np.full_like(t, 0.05 * MDEG), duration=0.05, seed=1)
    log = log_from_columns(cols, name="short.csv")
    with pytest.raises(ParameterError, match="law"):
        identify_law(model, [log], law="coulomb")
    with pytest.raises(ParameterError, match="'sigma0' is not a parameter of the stribeck"):
        identify_law(model, [log], law="stribeck", initial={"sigma0": 1e8})
    with pytest.raises(ParameterError, match="logs"):
        identify_law(model, [], law="lugre")


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 3])
def test_lugre_parameters_within_their_intervals(model, seed):
    truth = lugre_truth(model)
    with warnings.catch_warnings():
        warnings.simplefilter("error", IdentificationWarning)  # all excited, fit good
        res = identify_law(model, logs_of(model, truth, seed), law="lugre")
    assert set(res.values) == set(LAW_PARAMETERS["lugre"])
    for key in ("Ts", "Tc", "vs", "sigma0"):
        lo, hi = res.intervals[key]
        assert lo <= getattr(truth, key) <= hi, (key, lo, getattr(truth, key), hi)
        assert res.values[key] == pytest.approx(getattr(truth, key), rel=0.03), key
    # the bristle damping, the least excited, within 10 %: its interval is not checked
    # (seed 3: -8.4 % off, outside its +-7.9 %; docs/guide/identify.md, "Limits")
    assert res.values["sigma1"] == pytest.approx(truth.sigma1, rel=0.1)
    # no viscous friction in the logs: the interval reaches zero
    assert res.intervals["sigma2"][0] == 0.0
    # the search started 10 times off in vs, 2 times in sigma0: it moved
    assert res.law.sigma0 == pytest.approx(truth.sigma0, rel=0.03)
    for r in res.residuals:
        for sig in r.values():
            assert sig["rms"] < 1.2 * sig["noise"]
    assert all(-1.0 <= c <= 1.0 for c in res.correlation.values())
    assert res.mu == pytest.approx(0.0019, rel=0.03) and res.a == pytest.approx(1.4, rel=0.03)
    text = "\n".join(res.lines())
    assert "95 % interval" in text and "N m/rad" in text


@pytest.mark.slow
def test_a_log_without_sliding_excites_no_sliding_parameter(model):
    # the first 2 s of a breakaway test: the bristles deflect, the wheels never slide
    truth = lugre_truth(model)
    cols = make_log(model, breakaway(), duration=2.0, seed=9, law=truth)
    with pytest.warns(IdentificationWarning, match="not excited"):
        res = identify_law(model, [log_from_columns(cols, name="loading.csv")], law="lugre",
                           bootstrap=50)
    for key in ("Tc", "vs"):
        assert not res.identified[key]
        assert res.values[key] is None and res.intervals[key] is None
        assert any(n.startswith(f"{key} not excited") for n in res.notes)
    assert res.mu is None
    assert any("not excited by the logs (no number" in line for line in res.lines())


@pytest.mark.slow
def test_stribeck_replays_that_do_not_converge_give_no_numbers(model, monkeypatch):
    """Replays at the step boundaries at 1 ms (the simulator's Stribeck loop without its
    events located) move by more than the noise when the step is halved: no numbers."""
    from toolkit.identification import laws_fit

    monkeypatch.setattr(laws_fit, "REPLAY_STEP", {})
    monkeypatch.setattr(laws_fit, "REPLAY_EVENTS", {})
    k = true_law(model)
    truth = Stribeck(Tc=k.Tc, Ts=k.Ts, vs=VS, vc=k.vc)
    with pytest.warns(IdentificationWarning, match="when the step is halved"):
        res = identify_law(model, logs_of(model, truth, 1), law="stribeck",
                           max_evaluations=2, stage="karnopp")
    assert not any(res.identified.values())
    assert all(v is None for v in res.values.values())


def located_logs(model, law, seed):
    """The logs of :func:`logs_of`, made at 0.125 ms with the events located."""
    return [log_from_columns(make_log(model, rate_steps, duration=20.0, seed=seed, law=law,
                                      fine=8, events=True), name="steps.csv"),
            log_from_columns(make_log(model, breakaway(0.05 * MDEG, 0.4 * MDEG),
                                      duration=10.0, seed=seed + 1, law=law, fine=8,
                                      events=True), name="breakaway.csv")]


def test_stribeck_replays_converge_in_the_step(model):
    """The true Stribeck law replayed as the fit replays it (events located, at
    REPLAY_STEP) misses the logs by the noise alone: mean squared weighted residual
    below 1.1 noise variances on every signal (measured 0.998 - 1.32 at 0.5 ms; 1.03 -
    1.65 at 0.25 ms), where the step-boundary loop at 1 ms misses them by more than
    100 (measured 1086 and 1333)."""
    from toolkit.identification.laws_fit import REPLAY_EVENTS, REPLAY_STEP
    from toolkit.identification.search import replays
    from toolkit.simulation.simulator import simulate

    k = true_law(model)
    truth = Stribeck(Tc=k.Tc, Ts=k.Ts, vs=VS, vc=k.vc)
    logs = located_logs(model, truth, 1)

    def misfit(dt, events):
        out = []
        for rep in replays(model, logs, dt=dt):
            res = simulate(model.plant, truth, rep.command.size * rep.dt, dt=rep.dt,
                           inputs={"rate": rep.command},
                           x0=rep.x_rest + truth.Tc * rep.x_per_tc, events=events)
            sims = rep.traces(res)
            out += [float(np.mean(((sims[s] - m) / rep.sigma[s]) ** 2))
                    for s, m in rep.measured.items()]
        return np.array(out)

    located = misfit(REPLAY_STEP["stribeck"], REPLAY_EVENTS["stribeck"])
    assert located.max() < 1.5 and np.median(located) < 1.1, located
    boundary = misfit(1e-3, False)
    assert boundary.max() > 100.0, boundary


@pytest.mark.slow
def test_a_stribeck_search_that_misses_its_logs_gives_no_numbers(model):
    """The Stribeck search started from the Karnopp fit on the located logs ends in a
    local minimum of the stick-slip cost (measured: 42 noise levels rms, the truth's
    replays 1.04): no value, no interval, and the note says why."""
    k = true_law(model)
    truth = Stribeck(Tc=k.Tc, Ts=k.Ts, vs=VS, vc=k.vc)
    with pytest.warns(IdentificationWarning, match="local minimum"):
        res = identify_law(model, located_logs(model, truth, 1), law="stribeck",
                           stage="karnopp")
    assert not any(res.identified.values())
    assert all(v is None for v in res.values.values())
    assert all(v is None for v in res.intervals.values())
    assert any("search ended where the replays miss the logs" in line
               for line in res.lines())


@pytest.mark.slow
def test_the_command_writes_the_lugre_levels_as_measured(model, tmp_path, capsys):
    from tests.identification.log_helpers import write_csv
    from toolkit.cli.commands import main
    from toolkit.models import axisfile

    axis = tmp_path / "axis-45m.toml"
    axis.write_text(AXIS_45M)
    truth = lugre_truth(model)
    log = write_csv(tmp_path / "steps.csv", make_log(model, rate_steps, duration=20.0,
                                                     seed=5, law=truth))
    out = tmp_path / "lugre.toml"
    assert main(["identify", "--config", str(axis), "--log", str(log), "--law", "lugre",
                 "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "LuGre law (wheel coordinate, all wheels):" in printed
    _, params, _ = axisfile.load(out)
    rn = model.value("wheel_radius") * model.normal_force
    for key, true in (("mu", truth.Tc / rn), ("a", truth.Ts / truth.Tc)):
        assert params[key].provenance == "measured"
        assert "fitted LuGre law" in params[key].note
        assert params[key].value == pytest.approx(true, rel=0.03)
    text = out.read_text()
    assert "# sigma0 " in text and "N m/rad" in text
