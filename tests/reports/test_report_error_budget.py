"""The design document's error-budget section: its table and the sources it names."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from reports.error_budget import error_budget_section
from tests.example_axes import AXIS_34M
from toolkit.core.units import ARCSEC, DEG, MDEG
from toolkit.friction.dither import Dither
from toolkit.models.telescope import from_toml, gbt


def _ctx(model, dither):
    """What the section reads of a build's context (reports.context.Context): the
    budget of the run, with the dither when there is one, as the context makes it."""
    from toolkit.models.budget import error_budget

    dt = 1e-4 if dither is not None else 1e-3
    budget = error_budget(model, rate=0.3 * MDEG, dither=dither, duration=20.0, dt=dt,
                          window=(15.0, 20.0))
    return SimpleNamespace(model=model, rate=0.3 * MDEG, feasible=dither is not None,
                           needed=True, dithered=dither is not None, chosen_dither=dither,
                           duration=20.0, window=(15.0, 20.0), error_budget=budget,
                           dither_dt=lambda d: 1e-4 if d is not None else 1e-3)


def test_ideal_model_says_what_it_leaves_out():
    sec = error_budget_section(_ctx(gbt(), Dither(0.283 * DEG, 30.7)))
    assert sec.title == "Error budget"
    assert "<tab-error-budget>" in sec.body
    assert "continuous loops" in sec.body
    assert "It leaves out encoder quantisation, rate-sensor noise and wind" in sec.body
    assert sec.body.count("μdeg") >= 8  # the table's numbers, with their unit


@pytest.mark.parametrize("sampled", [True, False])
def test_servo_model_names_its_sources(tmp_path, sampled):
    path = tmp_path / "a34.toml"
    path.write_text(AXIS_34M)
    kw = {"controller": "sampled"} if sampled else {}
    model = from_toml(path, encoder_resolution=0.05 * ARCSEC, wind_torque_rms=300.0, **kw)
    sec = error_budget_section(_ctx(model, None))
    assert "encoder quantisation" in sec.body and "wind" in sec.body
    assert ("sampled at 100 Hz" in sec.body) == sampled
    assert "It leaves out rate-sensor noise" in sec.body


def test_budget_figure_parts_against_amplitude(tmp_path):
    """A dithered document's budget has one figure of the parts against the commanded
    amplitude: the dither's leakage predicted linear in it (at the chosen dither the
    budget's own prediction), the sensors' flat, the friction's falling."""
    from reports.error_budget import SPAN, budget_curves
    from toolkit.design.selection import select_dither

    path = tmp_path / "a34.toml"
    path.write_text(AXIS_34M)
    model = from_toml(path, controller="sampled", encoder_resolution=0.05 * ARCSEC)
    design = select_dither(model, model.friction, rate=0.3 * MDEG)
    assert design.feasible
    ctx = _ctx(model, design.dither())
    ctx.design = design
    sec = error_budget_section(ctx)
    assert list(sec.figures) == ["fig-budget"] and "<fig-budget>" in sec.body
    fig = sec.figures["fig-budget"]
    assert "amplitude" in fig.axes[0].get_xlabel() and "μdeg" in fig.axes[0].get_ylabel()
    amps, parts = budget_curves(model, design, rate=0.3 * MDEG)
    assert amps == pytest.approx(design.amplitude * SPAN)
    d = parts["dither"]
    assert d[-1] / d[0] == pytest.approx(SPAN[-1] / SPAN[0], rel=1e-12)
    chosen = int(np.argmin(np.abs(SPAN - 1.0)))
    assert d[chosen] == pytest.approx(ctx.error_budget.parts["dither"].rms_predicted,
                                      rel=1e-9)
    # the quantisation's line only where the budget predicts it (the encoder's input
    # moving a count or more per reading); the section says why when it does not
    from toolkit.models.budget import predicted_budget

    q = predicted_budget(model, design).parts["quantisation"]
    if q.rms_predicted is None:
        assert "quantisation" not in parts
        assert "quantisation's part has no prediction" in sec.body
    else:
        assert parts["quantisation"] == pytest.approx(q.rms_predicted, rel=1e-12)
    fr = parts["friction"][np.isfinite(parts["friction"])]
    assert fr.size > 5 and fr[-1] < fr[0]


def test_no_budget_figure_without_dither():
    sec = error_budget_section(_ctx(gbt(), None))
    assert sec.figures == {}
