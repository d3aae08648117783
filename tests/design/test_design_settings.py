"""The design's settings object and its public predictor (toolkit.design.selection), on a plant that
is not the GBT model: the two-mass axis of tests/design/test_design_plants.py."""

from __future__ import annotations

import copy
import dataclasses

import numpy as np
import pytest

from tests.design.test_design_plants import two_mass_plant
from toolkit.core.checks import ParameterError
from toolkit.core.units import MDEG
from toolkit.design.selection import (
    MARGIN,
    DesignSettings,
    DitherPredictor,
    Evaluation,
    design_chart,
    select_dither,
)
from toolkit.friction.karnopp import Karnopp

RATE = 0.3 * MDEG
LAW = Karnopp(1e8, 1.25e8, 0.67 * MDEG / 50)
SR = 1000.0  # Hz: the plant has no controller of its own


@pytest.fixture(scope="module")
def plant():
    return two_mass_plant()


@pytest.fixture(scope="module")
def settings():
    return DesignSettings(sample_rate=SR, check_need=False)


@pytest.fixture(scope="module")
def design(plant, settings):
    return select_dither(plant, LAW, rate=RATE, settings=settings)


def _state(obj) -> dict:
    """Every attribute of ``obj`` and of its engine, deep-copied (arrays included)."""
    state = {k: copy.deepcopy(v) for k, v in vars(obj).items() if k != "engine"}
    state.update({f"engine.{k}": copy.deepcopy(v) for k, v in vars(obj.engine).items()
                  if k != "loop"})
    return state


def _same(a, b) -> bool:
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return np.array_equal(a, b)
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, list | tuple):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    if hasattr(a, "__dict__") and not dataclasses.is_dataclass(a):
        # the loop: its data; its ``memo`` is a cache of pure results (the averaged loop's
        # poles per gain) shared by every predictor of the loop, which changes no answer
        def data(x):
            return {k: v for k, v in vars(x).items() if k != "memo"}
        return type(a) is type(b) and _same(data(a), data(b))
    return a == b


def test_defaults_are_held_once(settings):
    d = DesignSettings()
    assert (d.waveform, d.min_mode_ratio, d.samples_per_period, d.min_delivery,
            d.transient_time, d.margin, d.check_need) == ("sine", 3.0, 10.0, 0.03, 35.0,
                                                          MARGIN, True)
    assert dataclasses.replace(settings, margin=2.0).margin == 2.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        settings.margin = 2.0


@pytest.mark.parametrize("field, value, match", [
    ("margin", 0.5, "margin must be >= 1"),
    ("min_mode_ratio", 0.9, "min_mode_ratio must be >= 1"),
    ("samples_per_period", 1.5, "samples_per_period must be >= 2"),
    ("min_delivery", -0.1, "min_delivery must lie in"),
    ("transient_time", -1.0, "transient_time must be >= 0"),
    ("start_error", -1e-6, "start_error must be >= 0"),
    ("budget", 0.0, "budget must be > 0"),
    ("sample_rate", -10.0, "sample_rate must be > 0"),
    ("frequencies", [], "frequencies must not be empty"),
    ("frequencies", [30.0, np.inf], "frequencies must be finite"),
    ("amplitudes", [-1e-3], "amplitudes must be > 0"),
    ("waveform", "gaussian", "waveform must be one of"),
    ("check_need", 1, "check_need must be True or False"),
    ("choose_waveform", "yes", "choose_waveform must be True or False"),
    ("margin", "1.5", "margin must be a real number"),
])
def test_settings_reject_bad_fields_naming_them(plant, field, value, match):
    with pytest.raises(ParameterError, match=match) as made:
        DesignSettings(**{field: value})
    assert made.value.parameter == field
    # the keywords of select_dither are a thin layer over the settings: the same check
    with pytest.raises(ParameterError, match=match) as kw:
        select_dither(plant, LAW, rate=RATE, **{field: value})
    assert kw.value.parameter == field
    # and replace() checks the new value too
    with pytest.raises(ParameterError, match=match):
        dataclasses.replace(DesignSettings(), **{field: value})


def test_unknown_option_and_wrong_settings_type(plant):
    with pytest.raises(ParameterError, match="margn") as unknown:
        select_dither(plant, LAW, rate=RATE, margn=2.0)
    assert unknown.value.parameter == "margn"
    with pytest.raises(ParameterError, match="margn"):
        DesignSettings(margn=2.0)
    with pytest.raises(TypeError, match="settings must be a DesignSettings"):
        select_dither(plant, LAW, rate=RATE, settings={"margin": 2.0})


def test_rate_and_settings_are_passed_by_name(plant, settings):
    # the system (the plant and its friction) comes first; a rate or a settings object
    # in the friction's place is refused with the keyword to use
    with pytest.raises(ParameterError, match="rate=") as rate:
        select_dither(plant, RATE)
    assert rate.value.parameter == "friction"
    with pytest.raises(ParameterError, match="settings="):
        DitherPredictor(plant, settings, rate=RATE)
    with pytest.raises(ParameterError, match="positional"):
        select_dither(plant, LAW, RATE)
    with pytest.raises(ParameterError, match="positional"):
        DesignSettings("sine")


def test_keywords_and_settings_give_the_same_design(plant, settings, design):
    by_kw = select_dither(plant, LAW, rate=RATE, sample_rate=SR, check_need=False)
    assert by_kw.to_dict() == design.to_dict()
    assert by_kw.settings == design.settings == settings
    # keywords given with settings override its fields
    wider = select_dither(plant, LAW, rate=RATE, settings=settings, margin=2.0)
    assert wider.settings == dataclasses.replace(settings, margin=2.0)
    bound = next(c.bound for c in wider.constraints if c.name == "breakaway")
    assert bound == pytest.approx(2.0 / MARGIN * next(
        c.bound for c in design.constraints if c.name == "breakaway"), rel=1e-12)
    assert design.sample_rate == SR and design.mode_frequency > 0


def test_evaluate_changes_nothing_and_returns_a_frozen_result(plant, settings, design):
    pred = DitherPredictor(plant, LAW, rate=RATE, settings=settings)
    before = _state(pred)
    amps = design.amplitude * np.geomspace(0.2, 5.0, 7)
    first = pred.evaluate(amps)
    pred.evaluate(amps, [design.frequency], exact_decay=True)
    pred.evaluate(design.amplitude, design.frequency)
    after = _state(pred)
    assert before.keys() == after.keys()
    changed = [k for k in before if not _same(before[k], after[k])]
    assert changed == []
    # the same question gives the same answer, bit for bit
    again = pred.evaluate(amps)
    for f in dataclasses.fields(Evaluation):
        a, b = getattr(first, f.name), getattr(again, f.name)
        assert _same(dict(a) if f.name == "masks" else a,
                     dict(b) if f.name == "masks" else b), f.name
    assert first.cross_elevation_error.shape == (pred.frequencies.size, amps.size)
    with pytest.raises(dataclasses.FrozenInstanceError):
        first.feasible = None
    with pytest.raises(ValueError, match="read-only"):
        first.cross_elevation_error[0, 0] = 0.0
    with pytest.raises(TypeError):
        first.masks["budget"] = first.feasible


def test_predictor_is_what_the_design_evaluates(plant, settings, design):
    """The design's numbers are those of the public predictor at the chosen point
    (select_dither evaluates its last step through it, so equality is exact)."""
    pred = DitherPredictor(plant, LAW, rate=RATE, settings=settings)
    ev = pred.evaluate(design.amplitude, design.frequency)
    assert ev.cross_elevation_error[0, 0] == design.predicted_cross_elevation_error
    assert ev.elevation_error[0, 0] == design.predicted_elevation_error
    assert ev.wheel_amplitude[0, 0] == design.wheel_amplitude
    assert ev.transient[0, 0] == design.transient
    assert bool(ev.feasible[0, 0])
    for c in design.constraints:
        if c.name in ev.masks:
            assert bool(ev.masks[c.name][0, 0]) == c.satisfied, c.name
    # a smaller amplitude than the breakaway amplitude cannot reverse the wheel
    low = pred.evaluate(0.1 * pred.breakaway_amplitudes().min(), design.frequency)
    assert not low.feasible[0, 0] and not low.masks["breakaway"][0, 0]


def test_design_chart_takes_the_settings(plant, settings, design):
    chart = design_chart(plant, LAW, rate=RATE, settings=settings,
                         frequencies=[0.5 * design.frequency, design.frequency])
    assert chart.design.to_dict() == design.to_dict()
    # the chart's sampling region is that of the settings' sample rate: 10 samples per
    # period at 1000 Hz allow up to 100 Hz
    assert chart.masks["sampling"].all()
    tight = design_chart(plant, LAW, rate=RATE, settings=settings,
                         samples_per_period=1000 / 20,
                         frequencies=[10.0, 40.0])
    assert tight.masks["sampling"][:, 0].tolist() == [True, False]
